//! adverb's integration tests: one test binary (`cargo test` builds it from here).
//!
//! | module | proves |
//! |---|---|
//! | `author` | `adverb new` outside the repository: a passing check, then a wrong value, a panic and a stale build, each named |
//! | `balance` | the balance effect keeps every Poppy verb, neutral and tired, 2 cm inside its soles with arms and head untouched; `balance` and `apply` flag the tired push-ups |
//! | `sandbox` | every hostile plugin is caught, named and survived |
//! | `attacks` | the second hardening round: a cache swapped while loading, an address-space limit, summed `.scr` waits |
//! | `loading` | spec/plugin agreement, the compile cache, bad wasm |
//! | `formats` | H2H, .scr and BVH (the real files in tests/fixtures/bvh) convert without loss |
//! | `generic` | every effect: defaults in range, deterministic, the promised shape |
//! | `golden_cases` | every case under tests/golden passes, and the harness catches a wrong one |
//! | `kondo` | Kondo's real walks: imported, written back, every row reached on the simulator in its time |
//! | `rcb1_wire` | every RCB-1 command's bytes and reply against frames computed by hand, by a decoder of the test's own (driver and simulator each) |
//! | `dynamixel_play` | the player and the performer on the Poppy's simulated buses: clamped, every servo where the robot file's formula puts it on time, one sync write a frame, cues and capture, `adverb play` |
//! | `dynamixel_wire` | every Dynamixel 1.0 and 2.0 packet the driver uses against bytes built by hand (and ROBOTIS's worked examples), read back; the `dynamixel2` crate driving the bus simulator |
//! | `retarget` | the mocapbank capture on the KHR-1 through the bundled map: values by the map's formula, directions by the KHR-1's kinematics, another skeleton refused |
//! | `robot` | driver, simulator and player over a real pseudo-terminal, every line fault |
//! | `cognition` | the interaction rules, scenario by scenario (one per thesis rule), person memory |
//! | `cli` | the `adverb` command's stable forms |
//! | `aiml` | the AIML interpreter agrees with python-aiml on the conformance suite |
//! | `chat` | `adverb chat` end to end: transcript, simulator log, person memory, experiments, faults |
//! | `studio` | `adverb studio` in headless Chromium: chain editing against `adverb apply`, traps, play on the simulator, chat, uploads, rules, golden cases, tabs |
//! | `studio_work` | the studio never loses work, in Chromium: undo/redo, a restart, offline edits, two tabs, numbers, the keyboard, layout |
//! | `studio_verbs` | editing verbs in Chromium: a key dragged with the mouse and saved, the wave mirrored against a hand table, the pose editor, a pose captured from the simulator, presets across a restart, the A/B overlay's pixels, the timeline, play followed |
//! | `studio_guard` | the studio attacked over raw HTTP and WebSockets: tokens, Host and Origin, slowloris, a tab that never reads, a full disk under the rules, long lines, signals |
//! | `urdf` | the Poppy Humanoid's URDF forward kinematics against yourdfpy's table, through the library and `adverb kinematics` |
//! | `vision` | (with `--features vision`) golden face detections, recognition, face events on a clip |

mod browser;
mod support;

mod aiml;
mod attacks;
mod author;
mod balance;
mod chat;
mod cli;
#[cfg(feature = "vision")]
mod clip;
mod cognition;
mod dynamixel_play;
mod dynamixel_wire;
mod formats;
mod fuzz_replay;
mod generic;
mod golden_cases;
mod hardening;
mod kondo;
mod loading;
mod rcb1_wire;
mod retarget;
mod robot;
mod sandbox;
mod studio;
mod studio_guard;
mod studio_verbs;
mod studio_work;
mod urdf;
#[cfg(feature = "vision")]
mod vision;
