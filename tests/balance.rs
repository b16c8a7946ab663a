//! The `balance` effect on the Poppy Humanoid: every bundled verb, neutral and tired, keeps the
//! centre of mass and the zero-moment point at least 2 cm inside the soles' support polygon on
//! every frame, as the robot plays it, and every arm and head channel leaves exactly as it came;
//! `adverb balance` and `adverb apply` say when a motion comes close to falling.

use adverb_core::chain::{Chain, Stage};
use adverb_motion::Motion;
use adverb_motion::robot::RobotProfile;
use adverb_motion::robot::balance::Measure;

use crate::support::{adverb, effects_with_fixtures};

fn stage(words: &[&str]) -> Stage {
    let words: Vec<String> = words.iter().map(|w| w.to_string()).collect();
    Chain::stage_from_args(&words, effects_with_fixtures()).unwrap()
}

/// The arms' and the head's joints: the effect never moves them.
fn untouchable(name: &str) -> bool {
    ["shoulder", "elbow", "arm_z", "head"]
        .iter()
        .any(|p| name.contains(p))
}

#[test]
fn balance_keeps_every_poppy_verb_two_centimetres_inside_and_leaves_arms_and_head_alone() {
    let robot = RobotProfile::resolve("poppy-humanoid").unwrap();
    let effects = effects_with_fixtures();
    let mut checked = 0;
    for (name, verb) in &robot.verbs.motions {
        for tired in [false, true] {
            let mut before = Chain::default();
            if tired {
                before
                    .stages
                    .push(stage(&["posture", "posture=tired", "weight=1"]));
            }
            let mut with = before.clone();
            with.stages.push(stage(&["balance"]));
            let plain = before.run(effects, verb.clone(), Some(&robot));
            let run = with.run(effects, verb.clone(), Some(&robot));
            assert!(run.failures.is_empty(), "{name}: {:?}", run.failures);
            let at = format!("{name}{}", if tired { " tired" } else { "" });
            let report = adverb_robot::balance::played(&run.motion, &robot).unwrap();
            for m in [Measure::Static, Measure::Dynamic] {
                let worst = report.worst(m).unwrap();
                assert!(
                    report.margin(worst, m) >= 0.02 - 1e-4,
                    "{at}: {}",
                    report.describe(m)
                );
            }
            for c in plain
                .motion
                .channels
                .iter()
                .filter(|c| untouchable(&c.name))
            {
                let after = run.motion.channel(&c.name).unwrap();
                assert_eq!(after.samples, c.samples, "{at}: {} moved", c.name);
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 16, "8 verbs, neutral and tired");
}

/// The Poppy's push-ups with the tired posture at full weight, as the bundled rules play them
/// when it is tired.
const TIRED_PUSH_UPS: [&str; 7] = [
    "motions/robots/poppy-humanoid/push-ups.csv",
    "--robot",
    "poppy-humanoid",
    "--effect",
    "posture",
    "posture=tired",
    "weight=1",
];

#[test]
fn the_tired_push_ups_are_flagged_and_balance_on_the_khr1_changes_nothing() {
    let out = adverb(&[&["balance"][..], &TIRED_PUSH_UPS].concat());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("worst margins: static COM 1.1 cm inside the toe edge at frame 3 (1.33 s)"),
        "{stdout}"
    );
    assert!(
        stdout.contains(
            "warning: balance: comes close to tipping at 1.00 s: ZMP 0.1 cm inside the toe edge"
        ),
        "{stdout}"
    );
    let written = tempfile::tempdir().unwrap();
    let output = written.path().join("tired-push-ups.csv");
    let applied = adverb(
        &[
            &["apply"][..],
            &TIRED_PUSH_UPS,
            &["-o", output.to_str().unwrap()],
        ]
        .concat(),
    );
    let stderr = String::from_utf8_lossy(&applied.stderr);
    assert!(
        stderr.contains("warning: balance: comes close to tipping at 1.00 s"),
        "{stderr}"
    );
    // `adverb check` runs each effect's range corners (and the robot's postures) on the
    // robot's own motions and notes where balance suffers.
    let checked = adverb(&[
        "check",
        "effect-specs/posture.toml",
        "--robot",
        "poppy-humanoid",
    ]);
    let report = String::from_utf8_lossy(&checked.stdout);
    assert!(checked.status.success(), "{report}");
    assert!(
        report.contains("note balance: push-ups with posture = tired: comes close to tipping at 1.00 s: ZMP 0.1 cm inside the toe edge"),
        "{report}"
    );
    // The KHR-1 has no masses: the effect is the identity there.
    let khr1 = RobotProfile::khr1();
    let wave: Motion = khr1.basic_motion("wave-right-arm").unwrap();
    let chain = Chain {
        stages: vec![stage(&["balance"])],
    };
    let run = chain.run(effects_with_fixtures(), wave.clone(), Some(&khr1));
    assert!(run.failures.is_empty(), "{:?}", run.failures);
    assert_eq!(run.motion.channels, wave.channels);
}
