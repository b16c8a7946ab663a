#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
use adverb::effects::{Effects, LoadOptions};
use adverb::{Channel, Motion};
use std::time::Instant;
fn main() {
    let (effects, _) = Effects::load(&LoadOptions::default());
    let id = std::env::args().nth(1).unwrap_or("passthrough".into());
    let frames: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(100);
    let chans: usize = std::env::args()
        .nth(3)
        .map(|s| s.parse().unwrap())
        .unwrap_or(17);
    let plugin = effects.get(&id).unwrap();
    let p = plugin.spec().resolve([]).unwrap();
    let m = Motion::new(
        20.0,
        (0..chans)
            .map(|c| Channel::new(format!("c{c}"), vec![1.0; frames]))
            .collect(),
    );
    let n: usize = std::env::var("N")
        .map(|s| s.parse().unwrap())
        .unwrap_or(2000);
    let t = Instant::now();
    for _ in 0..n {
        let mut mm = m.clone();
        effects.host().apply(plugin, &p, &mut mm).unwrap();
    }
    println!("{:.1} us/call", t.elapsed().as_secs_f64() * 1e6 / n as f64);
}
