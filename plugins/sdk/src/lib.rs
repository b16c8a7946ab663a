//! The guest SDK for adverb effect plugins.
//!
//! An effect (an "adverb") is one function from parameters and a whole [`Motion`] to a new motion:
//!
//! ```
//! use adverb_plugin::{Motion, Params};
//!
//! pub fn apply(params: &Params, mut motion: Motion) -> Result<Motion, String> {
//!     let gain = params.float("gain")?;
//!     for channel in &mut motion.channels {
//!         channel.samples.iter_mut().for_each(|s| *s *= gain as f32);
//!     }
//!     Ok(motion)
//! }
//! # let p = Params::from_pairs([("gain", adverb_plugin::Value::Float(2.0))]);
//! # let m = Motion::new(20.0, vec![adverb_plugin::Channel::new("a", vec![1.0])]);
//! # assert_eq!(apply(&p, m).unwrap().channels[0].samples, vec![2.0]);
//! ```
//!
//! [`export_effect!`] turns such a function into the exports of the `adverb:effect@0.2.0` WIT world
//! when the crate is built for `wasm32`; on every other target the crate stays a normal library,
//! so the very same code can be unit-tested and benchmarked natively.
//!
//! The types here are the engine's own: the host (`adverb`) re-exports them, so a plugin and the
//! engine speak of one `Motion`.

// Lets the generated bindings name this crate the same way from inside and outside it.
extern crate self as adverb_plugin;

pub mod frames;
mod motion;
mod params;
pub mod table;

/// Declares an effect from its spec: one declaration of every parameter, in the spec the host
/// loads.
///
/// ```ignore
/// adverb_plugin::effect! {
///     spec: "../../effect-specs/gain.toml", // from the crate's Cargo.toml
///     apply: apply,                          // fn(&GainParams, Motion) -> Result<Motion, String>
/// }
/// ```
///
/// When the plugin compiles, the macro reads the spec and generates:
///
/// - `struct <Id>Params` (`GainParams` for id `gain`) with one typed field per `[[param]]`, named
///   after its id (`keep-last` → `keep_last`) and documented with its `doc`: `float` → `f64`,
///   `int` → `i64`, `bool`, `text` → `String`, `float-list` → `Vec<f64>`, `points` →
///   [`PiecewiseLinear`] (an `Option` of one when the spec allows an empty table), `enum` → a
///   Rust enum named after the parameter (`boundary` → `Boundary`, values in CamelCase, with
///   `name()` and `FromStr`); a misspelt field is a compile error;
/// - `pub fn run(&Params, Motion)`: the effect on the host's untyped parameters, for native
///   tests and benchmarks;
/// - the plugin's exports ([`export_effect!`] with the spec's text stamped in), on wasm32.
///
/// A changed spec recompiles the plugin (the spec is `include_str!`-ed), so the struct and the
/// spec cannot drift apart.
pub use adverb_plugin_macros::effect;
pub use frames::FrameReader;
pub use motion::{Channel, Motion, extent};
pub use params::{ParamType, Params, Value};
pub use table::PiecewiseLinear;

/// The version of the WIT contract (`plugins/wit/v0.2.0/effect.wit`) this SDK implements.
pub const API_VERSION: &str = "0.2.0";

#[cfg(target_arch = "wasm32")]
#[doc(hidden)]
pub mod __bindings {
    //! Generated guest bindings. Only [`export_effect!`](crate::export_effect) uses them.
    pub use wit_bindgen;

    wit_bindgen::generate!({
        path: "../wit/v0.2.0",
        world: "effect",
        pub_export_macro: true,
        default_bindings_module: "adverb_plugin::__bindings",
        runtime_path: "adverb_plugin::__bindings::wit_bindgen::rt",
    });

    pub use adverb::effect::types as wit;

    impl From<wit::Motion> for crate::Motion {
        fn from(m: wit::Motion) -> Self {
            let channels = m
                .channels
                .into_iter()
                .map(|c| crate::Channel {
                    name: c.name,
                    samples: c.samples,
                })
                .collect();
            crate::Motion {
                rate_hz: m.rate_hz,
                channels,
                speed: m.speed,
                durations: m.durations,
            }
        }
    }

    impl From<crate::Motion> for wit::Motion {
        fn from(m: crate::Motion) -> Self {
            let channels = m
                .channels
                .into_iter()
                .map(|c| wit::Channel {
                    name: c.name,
                    samples: c.samples,
                })
                .collect();
            wit::Motion {
                rate_hz: m.rate_hz,
                channels,
                speed: m.speed,
                durations: m.durations,
            }
        }
    }

    /// Sends the panic message to the host before the plugin traps, so the user reads why
    /// (without it a panic is only "wasm `unreachable` instruction executed"). Installed once.
    pub fn report_panics() {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            std::panic::set_hook(Box::new(|info| {
                adverb::effect::host::panicked(&info.to_string());
            }));
        });
    }

    /// Converts the host's parameter list into [`Params`](crate::Params).
    pub fn params(list: Vec<wit::Param>) -> crate::Params {
        crate::Params::from_pairs(list.into_iter().map(|p| {
            let value = match p.value {
                wit::Value::Float(x) => crate::Value::Float(x),
                wit::Value::Int(x) => crate::Value::Int(x),
                wit::Value::Boolean(x) => crate::Value::Bool(x),
                wit::Value::Text(x) => crate::Value::Text(x),
                wit::Value::FloatList(x) => crate::Value::FloatList(x),
            };
            (p.name, value)
        }))
    }
}

/// Exports an effect function as an adverb plugin.
///
/// ```ignore
/// adverb_plugin::export_effect! {
///     apply: apply,
///     spec: include_str!("../../../effect-specs/my-effect.toml"),
/// }
/// ```
///
/// - `apply` is a `fn(&Params, Motion) -> Result<Motion, String>`.
/// - `spec` is the text of the effect's spec file. It is stamped into the plugin, and the host
///   refuses to load the plugin with a spec that disagrees with it (so a stale build is caught).
///
/// On targets other than `wasm32` the macro expands to nothing.
#[macro_export]
macro_rules! export_effect {
    (apply: $apply:path, spec: $spec:expr $(,)?) => {
        #[cfg(target_arch = "wasm32")]
        const _: () = {
            use $crate::__bindings as __b;
            struct __Effect;
            impl __b::Guest for __Effect {
                fn describe() -> __b::wit::Description {
                    __b::report_panics();
                    __b::wit::Description {
                        version: ::core::env!("CARGO_PKG_VERSION").into(),
                        api_version: $crate::API_VERSION.into(),
                        spec: ($spec).into(),
                    }
                }
                fn apply(
                    params: ::std::vec::Vec<__b::wit::Param>,
                    motion: __b::wit::Motion,
                ) -> ::core::result::Result<__b::wit::Motion, ::std::string::String> {
                    __b::report_panics();
                    $apply(&__b::params(params), motion.into()).map(::core::convert::Into::into)
                }
            }
    $crate::__bindings::export!(__Effect with_types_in $crate::__bindings);
        };
    };
}
