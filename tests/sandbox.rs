//! The hostile fixture plugin, mode by mode: each failure is reported as a typed error naming
//! the plugin, the chain skips the stage and goes on, and the engine keeps working.

use adverb_core::Value;
use adverb_core::chain::{Chain, Stage};
use adverb_core::host::PluginErrorKind;

use crate::support::{effects_with_fixtures, small_motion};

fn hostile(mode: &str) -> Stage {
    let effects = effects_with_fixtures();
    let spec = effects.spec("hostile").unwrap();
    let params = spec.resolve([("mode", Value::Text(mode.into()))]).unwrap();
    Stage::new(spec, params).unwrap()
}

/// Runs `hostile(mode)` then `passthrough`, and returns the single failure.
fn failure_of(mode: &str) -> PluginErrorKind {
    let effects = effects_with_fixtures();
    let passthrough = Chain::stage_from_args(&["passthrough".to_string()], effects).unwrap();
    let chain = Chain {
        stages: vec![hostile(mode), passthrough],
    };
    let input = small_motion();
    let run = chain.run(effects, input.clone(), None);
    assert_eq!(run.failures.len(), 1, "{mode}: {:?}", run.failures);
    assert_eq!(run.failures[0].plugin, "hostile");
    assert_eq!(
        run.motion, input,
        "{mode}: the failed stage is skipped, the rest of the chain runs"
    );
    // The same plugin works again afterwards: no store is reused after a trap.
    let ok = Chain {
        stages: vec![hostile("ok")],
    }
    .run(effects, input.clone(), None);
    assert!(ok.failures.is_empty(), "{mode}: {:?}", ok.failures);
    run.failures[0].kind.clone()
}

#[test]
fn a_panic_is_reported_with_its_message() {
    assert_eq!(
        failure_of("trap"),
        PluginErrorKind::Panicked(
            "panicked: hostile plugin traps on purpose \
             (at tests/fixtures/plugins/hostile/src/lib.rs:10:19)"
                .into()
        )
    );
}

/// Raw traps, with no panic message from the plugin (an `unreachable` instruction, a load far
/// outside its memory): the host's own words for the trap, and the stage skipped.
#[test]
fn a_raw_trap_is_named_by_the_host() {
    assert_eq!(
        failure_of("unreachable"),
        PluginErrorKind::Trap("wasm trap: wasm `unreachable` instruction executed".into())
    );
    assert_eq!(
        failure_of("out-of-bounds"),
        PluginErrorKind::Trap("wasm trap: out of bounds memory access".into())
    );
}

/// A wasm32 plugin cannot ask for 3 GiB at all (Rust refuses with "capacity overflow" before
/// any memory grows): it is the memory cap all the same, not a bare trap.
#[test]
fn a_3_gib_allocation_is_the_memory_cap() {
    assert_eq!(
        failure_of("alloc-3gib"),
        PluginErrorKind::MemoryCap { limit_mib: 64 }
    );
}

#[test]
fn an_endless_loop_runs_out_of_fuel() {
    let kind = failure_of("spin");
    assert!(
        matches!(kind, PluginErrorKind::OutOfFuel { budget } if budget > 0),
        "{kind:?}"
    );
    assert!(kind.to_string().contains("fuel budget"));
}

#[test]
fn unbounded_allocation_hits_the_memory_cap() {
    let kind = failure_of("hog");
    assert_eq!(kind, PluginErrorKind::MemoryCap { limit_mib: 64 });
}

#[test]
fn nan_and_infinity_are_refused() {
    assert_eq!(
        failure_of("nan"),
        PluginErrorKind::NonFinite {
            channel: "right_elbow".into(),
            frame: 0,
            value: "NaN".into()
        }
    );
    assert!(
        matches!(failure_of("infinity"), PluginErrorKind::NonFinite { ref value, .. } if value == "inf")
    );
}

#[test]
fn wrong_shapes_are_refused() {
    for (mode, needle) in [
        (
            "drop-channel",
            "channels [\"right_elbow\"], expected [\"right_elbow\", \"neck\"]",
        ),
        ("rename-channel", "right_elbow_renamed"),
        ("ragged", "channel `neck` has 5 frames, `right_elbow` has 6"),
        ("change-rate", "frame rate 40 Hz instead of 20 Hz"),
    ] {
        let kind = failure_of(mode);
        assert!(
            matches!(kind, PluginErrorKind::BadShape(ref m) if m.contains(needle)),
            "{mode}: {kind:?}"
        );
    }
}

#[test]
fn a_plugin_error_message_is_passed_on() {
    assert_eq!(
        failure_of("error"),
        PluginErrorKind::Refused("hostile plugin refuses on purpose".into())
    );
}

#[test]
fn the_message_names_the_plugin() {
    let effects = effects_with_fixtures();
    let run = Chain {
        stages: vec![hostile("spin")],
    }
    .run(effects, small_motion(), None);
    let text = run.failures[0].to_string();
    assert!(
        text.starts_with("plugin `hostile`: ran out of its fuel budget"),
        "{text}"
    );
}

#[test]
fn limits_are_enforced_after_the_chain() {
    let effects = effects_with_fixtures();
    let robot = adverb_motion::robot::RobotProfile::khr1();
    let mut input = small_motion();
    input.channels[1].samples[2] = 200.0; // the neck's servo stops at 180
    let run = Chain {
        stages: vec![hostile("ok")],
    }
    .run(effects, input, Some(&robot));
    assert_eq!(run.motion.channels[1].samples[2], 180.0);
    let clamped = &run.clamped.clamped[0];
    assert_eq!((clamped.channel.as_str(), clamped.samples), ("neck", 1));
    assert_eq!(clamped.worst_deg, 20.0);
}

/// The sandbox offers one import, `adverb:effect/host.panicked`: a plugin that imports anything
/// else (here WASI's environment and clock, and a function of the host interface that does not
/// exist) is refused when it loads, naming the import.
#[test]
fn no_other_import_is_accepted() {
    use adverb_core::host::{HostOptions, PluginHost};
    let host = PluginHost::new(HostOptions::default());
    let spec = effects_with_fixtures().spec("hostile").unwrap().clone();
    for (import, needle) in [
        (
            r#"(import "wasi:cli/environment@0.2.0" (instance (export "get-environment" (func (result (list (tuple string string)))))))"#,
            "wasi:cli/environment@0.2.0",
        ),
        (
            r#"(import "wasi:clocks/monotonic-clock@0.2.0" (instance (export "now" (func (result u64)))))"#,
            "wasi:clocks/monotonic-clock@0.2.0",
        ),
        (
            r#"(import "adverb:effect/host@0.2.0" (instance (export "read-file" (func (param "path" string) (result string)))))"#,
            "read-file",
        ),
    ] {
        let wasm = wat::parse_str(format!("(component {import})")).unwrap();
        let e = host.load(spec.clone(), &wasm).err().expect("refused");
        assert!(
            matches!(e.kind, PluginErrorKind::Imports(ref m) if m.contains(needle)),
            "{import}: {e}"
        );
    }
}
