//! Every fuzz target's body (`engine/fuzz/src/lib.rs`) on stable: over its seed files and its
//! committed corpus (`engine/fuzz/corpus/<target>/`, what the fuzzers found worth keeping),
//! plus a bounded property run of random and mutated inputs. A panic in a reader fails here.

#[path = "../engine/fuzz/src/lib.rs"]
#[allow(dead_code)]
mod bodies;

use std::path::PathBuf;

use crate::support::repo;

fn inputs(target: &str, seeds: &[(&str, &str)]) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files = Vec::new();
    for (dir, ext) in seeds {
        let dir = repo().join(dir);
        if let Ok((_, found)) = adverb_limits::walk(&dir) {
            files.extend(
                found
                    .into_iter()
                    .filter(|f| f.extension().is_some_and(|e| e == *ext)),
            );
        }
    }
    if let Ok((_, corpus)) = adverb_limits::walk(&repo().join("engine/fuzz/corpus").join(target)) {
        files.extend(corpus);
    }
    files
        .into_iter()
        .map(|f| {
            let bytes = std::fs::read(&f).unwrap();
            (f, bytes)
        })
        .collect()
}

#[test]
fn every_corpus_replays_without_a_panic() {
    let mut total = 0;
    for (name, body, seeds) in bodies::TARGETS {
        let inputs = inputs(name, seeds);
        assert!(
            !inputs.is_empty() || *name == "rcb1_reply",
            "{name}: no seeds and no corpus"
        );
        for (file, bytes) in &inputs {
            let caught = std::panic::catch_unwind(|| body(bytes));
            assert!(caught.is_ok(), "{name} panicked on {}", file.display());
        }
        total += inputs.len();
    }
    assert!(total > 50, "{total} inputs replayed");
}

/// Each seed cut, byte-flipped and spliced, a bounded number of times with a fixed seed: a
/// stable, deterministic cousin of the fuzzers that runs in every `cargo test`.
#[test]
fn mutated_seeds_never_panic() {
    let mut rng = fastrand::Rng::with_seed(16);
    for (name, body, seeds) in bodies::TARGETS {
        if *name == "plugin" {
            continue; // Compiling each mutant is seconds; the corpus replay covers it.
        }
        let mut inputs: Vec<Vec<u8>> = inputs(name, seeds).into_iter().map(|(_, b)| b).collect();
        inputs.push(Vec::new());
        for round in 0..200 {
            let base = &inputs[round % inputs.len()];
            let mut m = base.clone();
            match rng.u8(0..3) {
                0 if !m.is_empty() => m.truncate(rng.usize(0..m.len())),
                1 if !m.is_empty() => {
                    for _ in 0..rng.usize(1..8) {
                        let i = rng.usize(0..m.len());
                        m[i] = rng.u8(..);
                    }
                }
                _ => {
                    let other = &inputs[rng.usize(0..inputs.len())];
                    let cut = rng.usize(0..=other.len());
                    m.extend_from_slice(&other[cut..]);
                }
            }
            let caught = std::panic::catch_unwind(|| body(&m));
            assert!(
                caught.is_ok(),
                "{name} panicked on a mutant of input {}",
                round % inputs.len()
            );
        }
    }
}
