//! `cargo bench --bench dynamixel`: a 25-servo pose streamed as sync writes to the Dynamixel bus
//! simulator on a real pseudo-terminal at 1 Mbps, next to the wire's own ceiling (the line's
//! bytes a second over a sync write's bytes), in Protocol 1.0 (MX-28, 2-byte goals) and 2.0
//! (XM430, 4-byte goals); then the same with every pose's positions read back (a bulk or sync
//! read, 25 status packets, each after the servo's 0.5 ms return delay).
//!
//! Last, the player itself: a motion of the Poppy Humanoid (every joint moving every frame)
//! played unpaced through `line::Output` on its two simulated buses, each pose one sync write
//! a bus of each servo's goal and speed (1.0: 4 bytes a servo), next to the busier bus's
//! ceiling (the buses are lines of their own, written one after the other).
//!
//! `-- --quick` streams 1 s instead of 5.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use adverb_robot::dynamixel::driver::{BusDriver, BusOptions};
use adverb_robot::dynamixel::model::Model;
use adverb_robot::dynamixel::sim::{BusConfig, BusSimulator};
use adverb_robot::dynamixel::{Protocol, Request};

const BAUD: u32 = 1_000_000;
const SERVOS: u8 = 25;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let seconds = if quick { 1.0 } else { 5.0 };
    println!("## A 25-servo pose streamed at 1 Mbps ({seconds} s each)\n");
    println!("| protocol | loop | bytes a pose | poses/s | ceiling | ratio |");
    println!("|---|---|---:|---:|---:|---:|");
    for (protocol, model) in [(Protocol::V1, "MX-28"), (Protocol::V2, "XM430-W350")] {
        let m = Model::named(model).unwrap();
        let ids: Vec<u8> = (1..=SERVOS).collect();
        let sim = BusSimulator::start(BusConfig {
            protocol,
            servos: ids.iter().map(|&id| (id, m)).collect(),
            baud: Some(BAUD),
            faults: Default::default(),
            seed: 1,
        })
        .expect("simulator");
        let mut bus =
            BusDriver::open(sim.path(), protocol, BAUD, BusOptions::default()).expect("bus");
        let goal = m.table.goal_position;
        let pose = |i: usize| -> Vec<(u8, u32)> {
            ids.iter()
                .map(|&id| (id, m.center() + ((i + usize::from(id)) % 200) as u32))
                .collect()
        };
        let write_bytes = Request::SyncWrite {
            address: goal.address,
            length: u16::from(goal.width),
            items: pose(0)
                .iter()
                .map(|&(id, v)| (id, v.to_le_bytes()[..usize::from(goal.width)].to_vec()))
                .collect(),
        }
        .encode(protocol)
        .unwrap()
        .len();
        let byte_s = 10.0 / f64::from(BAUD);
        // Sync writes alone: counted where the simulator takes them whole.
        let taken = || sim.stats().sync_writes.load(Ordering::Relaxed);
        for i in 0..50 {
            bus.sync_write(goal, &pose(i)).unwrap();
        }
        std::thread::sleep(Duration::from_millis(50));
        let (start, from) = (Instant::now(), taken());
        let mut i = 0;
        while start.elapsed().as_secs_f64() < seconds {
            bus.sync_write(goal, &pose(i)).unwrap();
            i += 1;
        }
        let rate = (taken() - from) as f64 / start.elapsed().as_secs_f64();
        let ceiling = 1.0 / (write_bytes as f64 * byte_s);
        println!(
            "| {protocol:?} | sync write | {write_bytes} | {rate:.0} | {ceiling:.0} | {:.1} % |",
            100.0 * rate / ceiling
        );
        std::thread::sleep(Duration::from_millis(200));
        // Write, then read every position back: the bus's round trip a pose.
        let present = m.table.present_position;
        let read = match protocol {
            Protocol::V1 => Request::BulkRead {
                items: ids
                    .iter()
                    .map(|&id| (id, present.address, u16::from(present.width)))
                    .collect(),
            },
            Protocol::V2 => Request::SyncRead {
                address: present.address,
                length: u16::from(present.width),
                ids: ids.clone(),
            },
        };
        let read_bytes = read.encode(protocol).unwrap().len();
        let status_bytes = adverb_robot::dynamixel::Status {
            id: 1,
            error: 0,
            params: vec![0; usize::from(present.width)],
        }
        .packet(protocol)
        .encode(protocol)
        .unwrap()
        .len();
        let (start, mut n) = (Instant::now(), 0usize);
        while start.elapsed().as_secs_f64() < seconds {
            bus.sync_write(goal, &pose(n)).unwrap();
            bus.read_many(present, &ids, false).unwrap();
            n += 1;
        }
        let rate = n as f64 / start.elapsed().as_secs_f64();
        let bytes = write_bytes + read_bytes + usize::from(SERVOS) * status_bytes;
        let delays = f64::from(SERVOS) * 500e-6;
        let ceiling = 1.0 / (bytes as f64 * byte_s + delays);
        println!(
            "| {protocol:?} | sync write + read back | {bytes} + 25 × 0.5 ms | {rate:.0} | {ceiling:.0} | {:.1} % |",
            100.0 * rate / ceiling
        );
        drop(bus);
        sim.stop().unwrap();
    }
    player(seconds);
    println!("\ntarget: sync writes at >= 90 % of the wire's ceiling");
}

/// The player on the Poppy's two buses (section 2 of the table).
fn player(seconds: f64) {
    use adverb_motion::robot::RobotProfile;
    use adverb_motion::{Channel, Motion};
    use adverb_robot::driver::DriverOptions;
    use adverb_robot::line::{RobotPort, Sim};
    use adverb_robot::player::{Frames, play};
    use std::sync::atomic::AtomicBool;

    let robot = RobotProfile::resolve("poppy-humanoid").expect("the bundled Poppy");
    let map = robot.servos.as_ref().expect("a robot file");
    // The larger bus's sync write of goal + speed blocks.
    let largest = map
        .buses
        .keys()
        .map(|bus| {
            let n = map.servos.values().filter(|s| &s.bus == bus).count();
            let items = (0..n).map(|id| (id as u8, vec![0; 4])).collect();
            let write = Request::SyncWrite {
                address: 30,
                length: 4,
                items,
            };
            (write.encode(Protocol::V1).unwrap().len(), n)
        })
        .max()
        .unwrap();
    let byte_s = 10.0 / f64::from(BAUD);
    let ceiling = 1.0 / (largest.0 as f64 * byte_s);
    let frames = (ceiling * seconds) as usize;
    // Each joint sweeps 10° around the middle of its limits, one degree a frame.
    let channels = robot
        .joints
        .iter()
        .map(|j| {
            let mid = (j.min + j.max) / 2.0;
            let samples = (0..frames).map(|i| mid + (i % 10) as f32).collect();
            Channel::new(&j.name, samples)
        })
        .collect();
    let motion = Motion::new(1000.0, channels);
    let port = RobotPort::BusSim {
        faults: Default::default(),
        seed: 1,
    };
    let mut line = port
        .open(&robot, DriverOptions::default())
        .expect("the buses");
    let start = line.output.pose(&robot).expect("a pose");
    let f = Frames::new(&motion, &robot, Some(&start), None, None).expect("frames");
    let Some(Sim::Buses(buses)) = &line.sim else {
        unreachable!("simulated")
    };
    let taken = || {
        buses
            .iter()
            .map(|(_, s)| s.stats().sync_writes.load(Ordering::Relaxed))
            .min()
            .unwrap()
    };
    let (t, from) = (Instant::now(), taken());
    play(&mut line.output, &f, &AtomicBool::new(false), true).expect("play");
    // Until the buses have taken every pose (the pseudo-terminals buffer a few).
    while taken() < from + frames as u64 && t.elapsed().as_secs_f64() < 2.0 * seconds + 5.0 {
        std::thread::sleep(Duration::from_micros(200));
    }
    let rate = (taken() - from) as f64 / t.elapsed().as_secs_f64();
    println!(
        "| V1 (the Poppy, {} servos on the busier bus) | player: goal + speed | {} | {rate:.0} | {ceiling:.0} | {:.1} % |",
        largest.1,
        largest.0,
        100.0 * rate / ceiling
    );
}
