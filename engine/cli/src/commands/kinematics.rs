//! `adverb kinematics`: every link's position at one frame of a motion, as CSV, so that a robot's
//! forward kinematics can be checked against any other implementation.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};

use adverb_motion::figure::slots_at;
use adverb_motion::formats::{self, Format};
use adverb_motion::robot::RobotProfile;
use adverb_motion::robot::urdf::Urdf;

/// Prints `link,x,y,z` (metres) for frame `frame` of `input` on `robot`: a URDF robot's links in
/// its root link's frame, or a profile's limb points (base, each joint's frame, tip) in its body
/// frame.
pub fn kinematics(input: &Path, robot: &str, frame: usize) -> Result<ExitCode> {
    let text = adverb_limits::read_text(input).map_err(|e| formats::FormatError::io(input, e))?;
    let format = Format::detect(input, &text).with_context(|| {
        format!(
            "{}: a motion file is .csv, .h2h.csv, .scr or .bvh",
            input.display()
        )
    })?;
    // A .urdf file alone, or a robot by name or file: its URDF if a robot file describes it,
    // else its profile's limbs. H2H and .scr files name their channels through a profile.
    let (urdf, profile) = if robot.to_ascii_lowercase().ends_with(".urdf") {
        (Some(Urdf::load(Path::new(robot))?), RobotProfile::khr1())
    } else {
        let profile = RobotProfile::resolve(robot)?;
        (profile.urdf.clone(), profile)
    };
    let motion = formats::parse(&text, input, format, &profile)?.motion;
    if frame >= motion.frames() {
        bail!(
            "{}: frame {frame} is past the motion's last frame {} (frames count from 0)",
            input.display(),
            motion.frames().saturating_sub(1)
        );
    }
    let mut out = String::from("link,x,y,z\n");
    match urdf {
        Some(urdf) => urdf_rows(&urdf, &motion, frame, &mut out),
        None => profile_rows(&profile, &motion, frame, &mut out)?,
    }
    // A reader that stops early (`| head`) is no error.
    match std::io::stdout().lock().write_all(out.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(ExitCode::SUCCESS),
    }
}

fn urdf_rows(urdf: &Urdf, motion: &adverb_motion::Motion, frame: usize, out: &mut String) {
    let unknown: Vec<&str> = motion
        .channels
        .iter()
        .map(|c| c.name.as_str())
        .filter(|n| urdf.joint(n).is_none_or(|j| !j.kind.moves()))
        .collect();
    if !unknown.is_empty() {
        eprintln!(
            "warning: ignored, no joints of {}: {}",
            urdf.name,
            unknown.join(", ")
        );
    }
    let held: Vec<&str> = urdf
        .joints
        .iter()
        .filter(|j| j.kind.moves() && motion.channel(&j.name).is_none())
        .map(|j| j.name.as_str())
        .collect();
    if !held.is_empty() {
        eprintln!("note: at 0, not in the motion: {}", held.join(", "));
    }
    // A turning joint's channel is in degrees, a sliding one's in metres.
    let value = |name: &str| {
        let joint = urdf.joint(name)?;
        let v = f64::from(motion.channel(name)?.samples[frame]);
        Some(match joint.kind {
            adverb_motion::robot::urdf::JointKind::Prismatic => v,
            _ => v.to_radians(),
        })
    };
    for (link, p) in urdf.link_positions(value) {
        writeln!(out, "{link},{:.9},{:.9},{:.9}", p.x, p.y, p.z).unwrap();
    }
}

fn profile_rows(
    robot: &RobotProfile,
    motion: &adverb_motion::Motion,
    frame: usize,
    out: &mut String,
) -> Result<()> {
    let Some(body) = &robot.kinematics else {
        bail!("the {} profile has no [kinematics]", robot.name);
    };
    let slot_of = |n: &str| robot.joint(n).map(|j| j.slot);
    let pose = body.pose(&slots_at(motion, robot, frame), &robot.home, slot_of)?;
    for (limb, posed) in body.limbs.iter().zip(&pose) {
        let names = std::iter::once("base".to_string())
            .chain(limb.links.iter().map(|j| j.joint.clone()))
            .chain(limb.tip.map(|_| "tip".to_string()));
        // The profiles' lengths are millimetres.
        for (name, p) in names.zip(&posed.points) {
            let m = p / 1000.0;
            writeln!(out, "{}/{name},{:.9},{:.9},{:.9}", limb.name, m.x, m.y, m.z).unwrap();
        }
    }
    Ok(())
}
