//! The WebAssembly plugin host: compiles effect components once (with an on-disk cache of
//! precompiled artifacts), checks each plugin against its spec, and runs it in a sandbox.
//!
//! Sandbox: the linker defines one import, `host.panicked` (a plugin's panic message, kept for
//! the error), so a plugin that wants files, a clock, the network or the environment fails to
//! load; every call gets a fuel budget (scaled with the
//! motion's sample count) and runs under a memory cap. A plugin's store and instance are kept
//! for its next call only after a fully successful call; after a trap, fuel or memory
//! exhaustion, an error or a malformed result they are dropped, so nothing survives a failure.
//! Whatever a plugin returns is checked (shape, rate, speed bytes, finiteness) before use.

use std::hash::{Hash, Hasher};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use sha2::{Digest, Sha256};
use wasmtime::component::{Component, Linker};
use wasmtime::{Config, Engine, InstanceAllocationStrategy, PoolingAllocationConfig, Store, Trap};

use crate::cache::CacheDir;
use crate::spec::{EffectSpec, SUPPORTED_APIS};
use crate::{Params, Value};
use adverb_motion::{Channel, Motion};

/// The bindings of contract v0.2.0, the SDK's. The WIT files are frozen: a new contract version
/// gets a module of its own, and the host converts its types to the engine's.
mod wit {
    wasmtime::component::bindgen!({
        path: "../../plugins/wit/v0.2.0",
        world: "effect",
    });
    pub use self::adverb::effect::types::*;
}

/// The bindings of contract v0.1.0: motions without durations, no imports. A v0.1 plugin that
/// keeps the frame count keeps the durations; one that changes it gives each output frame the
/// duration of the input frame at the same relative place ([`v0_1_durations`]).
mod wit_v0_1 {
    wasmtime::component::bindgen!({
        path: "../../plugins/wit/v0.1.0",
        world: "effect",
    });
    pub use self::adverb::effect::types::*;
}

/// How many plugin instances may exist at once (running, or kept idle between calls).
const POOL_SLOTS: u32 = 64;

/// How many idle instances each plugin keeps for its next calls.
const IDLE_INSTANCES: usize = 2;

/// How many idle instances all plugins keep together: the rest of the pool stays free for
/// calls, so a chain of more distinct plugins than the pool has slots still runs.
const IDLE_TOTAL: usize = POOL_SLOTS as usize / 2;

/// The most fuel one call gets, however large its motion: about 3 s of a plugin that never
/// ends (measured 3.3e9 fuel/s on the 2-core box), instead of a budget that grows without
/// bound with the motion.
pub const MAX_FUEL: u64 = 10_000_000_000;

/// The most memory a plugin may be given, MiB: a wasm32 memory holds at most 4 GiB.
pub const MAX_MEMORY_MIB: usize = 4096;

/// The slowest RCB-1 speed byte (0 is fastest); a result's speed bytes are checked like its
/// samples.
const MAX_SPEED_BYTE: u8 = 7;

/// The longest message a plugin's own error may put in front of the user, bytes.
const MAX_PLUGIN_MESSAGE: usize = 1024;

/// Resource limits for one plugin call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sandbox {
    /// The most linear memory a plugin may hold, in bytes (64 MiB by default; the host holds
    /// it to 1 MiB ..= [`MAX_MEMORY_MIB`]).
    pub memory_bytes: usize,
    /// Fuel (roughly, WebAssembly instructions) every call gets regardless of size.
    pub fuel_base: u64,
    /// Extra fuel per input sample (channels x frames).
    pub fuel_per_sample: u64,
}

impl Default for Sandbox {
    fn default() -> Self {
        Sandbox {
            memory_bytes: 64 << 20,
            fuel_base: 200_000_000,
            fuel_per_sample: 20_000,
        }
    }
}

impl Sandbox {
    /// The fuel a call on `samples` input samples gets, at most [`MAX_FUEL`].
    pub fn fuel_for(&self, samples: usize) -> u64 {
        self.fuel_base
            .saturating_add(self.fuel_per_sample.saturating_mul(samples as u64))
            .min(MAX_FUEL)
    }
}

/// A plugin that failed to load or to run. It names the plugin; the chain skips the stage.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("plugin `{plugin}`: {kind}")]
pub struct PluginError {
    /// The effect id.
    pub plugin: String,
    /// What went wrong.
    pub kind: PluginErrorKind,
}

/// What went wrong with a plugin.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PluginErrorKind {
    /// The wasm file could not be found or read.
    #[error("cannot read {path}: {message}")]
    Read {
        /// Where it was looked for.
        path: String,
        /// Why it failed.
        message: String,
    },
    /// Not a valid component (or SDK-built core module), or it does not implement the world.
    #[error("not a valid adverb:effect plugin (0.2.0 or 0.1.0): {0}")]
    Invalid(String),
    /// The plugin imports something the host does not offer.
    #[error(
        "it imports something the host does not offer (plugins get no files, clock or network; build it for wasm32-unknown-unknown with adverb-plugin): {0}"
    )]
    Imports(String),
    /// Built against a WIT version this engine does not load.
    #[error(
        "built against API {found}, this engine loads {supported}; rebuild it with the current adverb-plugin"
    )]
    ApiVersion {
        /// The plugin's API version.
        found: String,
        /// The versions this engine loads.
        supported: String,
    },
    /// The spec stamped into the plugin disagrees with the spec file it is loaded with.
    #[error("it was built against a different spec than {spec}: {}. Rebuild the plugin (`adverb build` in its folder; inside the adverb repository, `cargo build`), or fix the spec", differences.join("; "))]
    SpecMismatch {
        /// The spec file.
        spec: String,
        /// What differs.
        differences: Vec<String>,
    },
    /// The plugin trapped (an out-of-bounds access, `unreachable`...).
    #[error("trapped: {0}")]
    Trap(String),
    /// The plugin panicked; the message is its own, shortened and without control characters.
    #[error("{0}")]
    Panicked(String),
    /// The call used up its fuel budget (an endless or far too slow loop).
    #[error("ran out of its fuel budget of {budget} (an endless or far too slow loop?)")]
    OutOfFuel {
        /// The budget the call had.
        budget: u64,
    },
    /// The plugin tried to grow its memory past the cap.
    #[error("tried to use more than its memory cap of {limit_mib} MiB")]
    MemoryCap {
        /// The cap, in MiB.
        limit_mib: usize,
    },
    /// A chain names this effect, but it is not loaded.
    #[error("the effect is not loaded")]
    NotLoaded,
    /// The stage names a posture (its offsets are posture minus home) or mirrors (by the
    /// profile's left ↔ right pairs): either needs a robot profile.
    #[error(
        "this stage needs a robot profile (a posture's offsets are posture minus home; a mirror \
         reads the profile's left and right pairs)"
    )]
    NeedsRobot,
    /// The plugin returned an error message of its own.
    #[error("{0}")]
    Refused(String),
    /// The result is not a motion this stage may return.
    #[error("returned a malformed motion: {0}")]
    BadShape(String),
    /// The result holds NaN or an infinity.
    #[error("returned {value} in channel `{channel}` at frame {frame}")]
    NonFinite {
        /// The channel.
        channel: String,
        /// The frame.
        frame: usize,
        /// The value (`NaN`, `inf`, `-inf`).
        value: String,
    },
}

/// What one successful call used of its sandbox: how close a plugin runs to its limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CallUse {
    /// Fuel the call burned, of `fuel_budget`.
    pub fuel: u64,
    /// The call's fuel budget.
    pub fuel_budget: u64,
    /// The largest linear memory the instance has had, bytes, of `memory_cap`.
    pub memory_bytes: usize,
    /// The memory cap.
    pub memory_cap: usize,
}

/// Where compiled plugins are cached, and how.
#[derive(Debug, Clone, Default)]
pub struct HostOptions {
    /// The folder for precompiled artifacts; `None` compiles every time.
    pub cache_dir: Option<PathBuf>,
    /// Limits for each call.
    pub sandbox: Sandbox,
}

impl HostOptions {
    /// The default cache folder: `$ADVERB_CACHE_DIR`, else `$XDG_CACHE_HOME/adverb`, else
    /// `~/.cache/adverb`.
    pub fn default_cache_dir() -> Option<PathBuf> {
        if let Some(dir) = std::env::var_os("ADVERB_CACHE_DIR") {
            return Some(dir.into());
        }
        if let Some(dir) = std::env::var_os("XDG_CACHE_HOME") {
            return Some(PathBuf::from(dir).join("adverb"));
        }
        std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache").join("adverb"))
    }
}

/// A checked component, ready to instantiate, in the contract version it implements.
enum Pre {
    V0_2(wit::EffectPre<CallState>),
    V0_1(wit_v0_1::EffectPre<CallState>),
}

/// A live instance of a [`Pre`].
enum Instance {
    V0_2(wit::Effect),
    V0_1(wit_v0_1::Effect),
}

impl Pre {
    /// The contract a component implements: the exports' types tell (0.2's motion has
    /// `durations`), newest first.
    fn new(pre: wasmtime::component::InstancePre<CallState>) -> wasmtime::Result<Pre> {
        match wit::EffectPre::new(pre.clone()) {
            Ok(v0_2) => Ok(Pre::V0_2(v0_2)),
            Err(newest) => wit_v0_1::EffectPre::new(pre)
                .map(Pre::V0_1)
                .map_err(|_| newest),
        }
    }

    fn instantiate(&self, store: &mut Store<CallState>) -> wasmtime::Result<Instance> {
        Ok(match self {
            Pre::V0_2(pre) => Instance::V0_2(pre.instantiate(store)?),
            Pre::V0_1(pre) => Instance::V0_1(pre.instantiate(store)?),
        })
    }
}

impl Instance {
    /// `(version, api_version, spec)`.
    fn describe(&self, store: &mut Store<CallState>) -> wasmtime::Result<(String, String, String)> {
        Ok(match self {
            Instance::V0_2(e) => {
                let d = e.call_describe(store)?;
                (d.version, d.api_version, d.spec)
            }
            Instance::V0_1(e) => {
                let d = e.call_describe(store)?;
                (d.version, d.api_version, d.spec)
            }
        })
    }

    /// Calls `apply`. `motion` is moved across and given back unchanged; the outer error is a
    /// trap, the inner one the plugin's own message.
    fn apply(
        &self,
        store: &mut Store<CallState>,
        params: &Params,
        motion: &mut Motion,
    ) -> wasmtime::Result<Result<Motion, String>> {
        let input = std::mem::replace(motion, Motion::new(0.0, Vec::new()));
        match self {
            Instance::V0_2(e) => {
                let input = into_wit_motion(input);
                let result = e.call_apply(store, &to_wit_params(params), &input);
                *motion = from_wit_motion(input);
                Ok(result?.map(from_wit_motion))
            }
            Instance::V0_1(e) => {
                let (input, durations) = into_v0_1_motion(input);
                let result = e.call_apply(store, &to_v0_1_params(params), &input);
                *motion = from_v0_1_motion(input, durations.clone());
                Ok(result?.map(|out| {
                    let frames = out.channels.first().map_or(0, |c| c.samples.len());
                    let durations = durations.and_then(|d| v0_1_durations(&d, frames));
                    from_v0_1_motion(out, durations)
                }))
            }
        }
    }
}

/// A loaded, checked plugin, ready to instantiate.
pub struct Plugin {
    spec: EffectSpec,
    pre: Pre,
    version: String,
    cached: bool,
    /// Instances whose last call succeeded, kept for the next call: no instantiation, and their
    /// memory is already grown and mapped. An instance that failed in any way is dropped.
    idle: Mutex<Vec<Warm>>,
    /// Idle instances of every plugin of this host, held to [`IDLE_TOTAL`].
    idle_total: Arc<AtomicUsize>,
}

impl Drop for Plugin {
    fn drop(&mut self) {
        let kept = self.idle.get_mut().map_or(0, |idle| idle.len());
        self.idle_total.fetch_sub(kept, Ordering::Relaxed);
    }
}

/// A live instance and its store.
struct Warm {
    store: Store<CallState>,
    effect: Instance,
}

impl Plugin {
    /// The spec the plugin was loaded with.
    pub fn spec(&self) -> &EffectSpec {
        &self.spec
    }

    /// The plugin crate's version, as the plugin reports it.
    pub fn version(&self) -> &str {
        &self.version
    }

    /// Whether its compiled code came from the cache.
    pub fn was_cached(&self) -> bool {
        self.cached
    }
}

/// Per-call state: the memory cap and whether it was hit, and the plugin's panic message.
struct CallState {
    cap: MemoryCap,
    panic: Option<String>,
}

impl wit::adverb::effect::types::Host for CallState {}

impl wit::adverb::effect::host::Host for CallState {
    fn panicked(&mut self, message: String) {
        // Rust's hook writes "panicked at FILE:LINE:COL:\nMESSAGE"; one line reads better.
        let message = match message
            .strip_prefix("panicked at ")
            .and_then(|m| m.split_once(":\n"))
        {
            Some((place, text)) => format!("panicked: {text} (at {place})"),
            None => format!("panicked: {message}"),
        };
        self.panic = Some(plugin_text(&message));
    }
}

struct MemoryCap {
    limit: usize,
    hit: bool,
    /// The largest linear memory the instance has grown to, bytes.
    peak: usize,
}

impl wasmtime::ResourceLimiter for MemoryCap {
    fn memory_growing(
        &mut self,
        _current: usize,
        desired: usize,
        _max: Option<usize>,
    ) -> wasmtime::Result<bool> {
        self.peak = self.peak.max(desired);
        if desired > self.limit {
            self.hit = true;
            // An error (not `Ok(false)`) ends the call at once instead of letting the guest's
            // allocator abort with a less helpful trap.
            return Err(wasmtime::Error::msg("memory cap exceeded"));
        }
        Ok(true)
    }

    fn memory_grow_failed(&mut self, _error: wasmtime::Error) -> wasmtime::Result<()> {
        // Allowed by the cap but refused (the pool's maximum, or the system): still the cap.
        self.hit = true;
        Err(wasmtime::Error::msg("memory growth failed"))
    }

    fn table_growing(
        &mut self,
        _current: usize,
        desired: usize,
        _max: Option<usize>,
    ) -> wasmtime::Result<bool> {
        Ok(desired <= 100_000)
    }
}

/// Compiles and runs plugins.
pub struct PluginHost {
    engine: Engine,
    linker: Linker<CallState>,
    options: HostOptions,
    idle_total: Arc<AtomicUsize>,
    cache: Option<CacheDir>,
    cache_refused: Option<CacheRefused>,
    no_pool: Option<NoPool>,
}

/// The engine for plugins of at most `memory_bytes` of memory, and why it has no pool if it has
/// none.
///
/// A call without an idle instance instantiates one; a pool of pre-reserved slots makes that
/// cheap, and keeping a slot's pages resident (zeroed by memset on release, which touches only
/// what was used) spares the page faults a fresh mapping would take. The pool reserves address
/// space for every slot up front (4 GiB and guard pages each, about 260 GB in all), which a
/// process under an address-space limit (`ulimit -v`, `prlimit --as`, many containers) cannot
/// have: then each memory is reserved when an instance is made, only as large as the sandbox
/// allows, with explicit bounds checks in the compiled code instead of guard pages.
fn engine(memory_bytes: usize) -> (Engine, Option<NoPool>) {
    let mut config = Config::new();
    config.consume_fuel(true);
    config.cranelift_opt_level(wasmtime::OptLevel::Speed);
    let mut pool = PoolingAllocationConfig::new();
    pool.total_component_instances(POOL_SLOTS)
        .total_core_instances(4 * POOL_SLOTS)
        .total_memories(POOL_SLOTS)
        .total_tables(2 * POOL_SLOTS)
        .max_memory_size(memory_bytes)
        .linear_memory_keep_resident(memory_bytes)
        .table_keep_resident(64 << 10);
    config.allocation_strategy(InstanceAllocationStrategy::Pooling(pool));
    let why = match Engine::new(&config) {
        Ok(engine) => return (engine, None),
        Err(e) => format!("{e:#}"),
    };
    config
        .allocation_strategy(InstanceAllocationStrategy::OnDemand)
        .memory_reservation(memory_bytes as u64)
        .memory_reservation_for_growth(0)
        .memory_guard_size(64 << 10);
    let engine = Engine::new(&config).expect("an on-demand engine reserves nothing up front");
    (engine, Some(NoPool { why }))
}

/// The plugin memory pool could not be reserved (an address-space limit), so each instance
/// reserves its own memory; everything runs, instantiation is slower.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "plugin memories are reserved per instance, not pooled: reserving the pool's address space \
     failed ({why}); is an address-space limit set (`ulimit -v`)? Effects run, each new \
     instance a little slower"
)]
pub struct NoPool {
    /// What reserving the pool said.
    pub why: String,
}

/// The compile cache folder could not be used safely, so plugins are compiled without it.
///
/// A compiled plugin is native code that adverb runs: whoever can write the cache folder can
/// run code as the user. The folder must therefore be the user's own and writable by nobody
/// else (it is created so); a cached file also carries a SHA-256 of its contents, so a file
/// damaged by accident is compiled again instead of executed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("compile cache {}: {why}; plugins are compiled without it", dir.display())]
pub struct CacheRefused {
    /// The folder.
    pub dir: PathBuf,
    /// Why it was not used.
    pub why: String,
}

impl PluginHost {
    /// A host with the given cache and sandbox settings.
    pub fn new(mut options: HostOptions) -> PluginHost {
        let memory = &mut options.sandbox.memory_bytes;
        *memory = (*memory).clamp(1 << 20, MAX_MEMORY_MIB << 20);
        let (cache, cache_refused) = match options.cache_dir.as_deref().map(CacheDir::open) {
            None => (None, None),
            Some(Ok(cache)) => (Some(cache), None),
            Some(Err(why)) => (
                None,
                Some(CacheRefused {
                    dir: options.cache_dir.take().expect("given"),
                    why,
                }),
            ),
        };
        let (engine, no_pool) = engine(options.sandbox.memory_bytes);
        // One host function: the sandbox is a linker that offers nothing else.
        let mut linker = Linker::new(&engine);
        wit::Effect::add_to_linker::<_, wasmtime::component::HasSelf<CallState>>(
            &mut linker,
            |state| state,
        )
        .expect("one definition of the host interface");
        PluginHost {
            engine,
            linker,
            options,
            idle_total: Arc::new(AtomicUsize::new(0)),
            cache,
            cache_refused,
            no_pool,
        }
    }

    /// Why plugin memories are not taken from a pool, if they are not.
    pub fn no_pool(&self) -> Option<&NoPool> {
        self.no_pool.as_ref()
    }

    /// Why the compile cache folder given is not used, if it is not.
    pub fn cache_refused(&self) -> Option<&CacheRefused> {
        self.cache_refused.as_ref()
    }

    /// Loads a plugin from its wasm bytes (a component, or a core module built with
    /// adverb-plugin, which is turned into a component here), compiling it or taking it from the
    /// cache, and checks it against `spec`.
    pub fn load(&self, spec: EffectSpec, wasm: &[u8]) -> Result<Plugin, PluginError> {
        let fail = |kind| PluginError {
            plugin: spec.id.clone(),
            kind,
        };
        let (component, cached) = self.compile(wasm).map_err(&fail)?;
        let ((pre, version), cached) = match self.check(&spec, &component) {
            Ok(checked) => (checked, cached),
            // A cached artifact that is not this plugin (one written under its key by someone
            // or something else) is the cache's fault, not the plugin's: compile it again.
            Err(_) if cached => {
                let component = self.compile_fresh(wasm).map_err(&fail)?;
                (self.check(&spec, &component).map_err(&fail)?, false)
            }
            Err(kind) => return Err(fail(kind)),
        };
        Ok(Plugin {
            spec,
            pre,
            version,
            cached,
            idle: Mutex::new(Vec::new()),
            idle_total: Arc::clone(&self.idle_total),
        })
    }

    /// Links `component`, asks it what it is, and checks that against `spec`: the instance
    /// template and the plugin's version.
    fn check(
        &self,
        spec: &EffectSpec,
        component: &Component,
    ) -> Result<(Pre, String), PluginErrorKind> {
        let pre = self
            .linker
            .instantiate_pre(component)
            .map_err(|e| PluginErrorKind::Imports(format!("{e:#}")))?;
        let pre = Pre::new(pre).map_err(|e| PluginErrorKind::Invalid(format!("{e:#}")))?;
        let mut store = self.store(self.options.sandbox.fuel_base);
        let (version, api_version, built_spec) = pre
            .instantiate(&mut store)
            .and_then(|effect| effect.describe(&mut store))
            .map_err(|e| {
                classify(
                    e,
                    &store,
                    self.options.sandbox.fuel_base,
                    self.options.sandbox.memory_bytes,
                )
            })?;
        if !SUPPORTED_APIS.contains(&api_version.as_str()) {
            return Err(PluginErrorKind::ApiVersion {
                found: api_version,
                supported: SUPPORTED_APIS.join(", "),
            });
        }
        let built_path = PathBuf::from(format!("<spec built into {}>", spec.wasm));
        let differences = match EffectSpec::parse(&built_spec, &built_path) {
            Ok(built) => spec.contract_differences(&built),
            Err(e) => vec![format!("its built-in spec does not parse: {e}")],
        };
        if !differences.is_empty() {
            return Err(PluginErrorKind::SpecMismatch {
                spec: spec.path.display().to_string(),
                differences,
            });
        }
        Ok((pre, version))
    }

    /// Runs a plugin once on a motion with fully resolved parameters and checks the result,
    /// replacing `motion` with it. On an error `motion` is left as it was, so a chain can skip
    /// the stage. The motion is moved across, not copied, on the host side.
    ///
    /// Each call gets the fuel budget for its size and a reset memory-cap flag. It runs in an
    /// instance kept from an earlier successful call of this plugin when there is one, else in
    /// a fresh one; after any failure the instance is dropped, never reused.
    pub fn apply(
        &self,
        plugin: &Plugin,
        params: &Params,
        motion: &mut Motion,
    ) -> Result<(), PluginError> {
        self.apply_measured(plugin, params, motion).map(|_| ())
    }

    /// [`PluginHost::apply`], saying what the call used of its sandbox.
    pub fn apply_measured(
        &self,
        plugin: &Plugin,
        params: &Params,
        motion: &mut Motion,
    ) -> Result<CallUse, PluginError> {
        let fail = |kind| PluginError {
            plugin: plugin.spec.id.clone(),
            kind,
        };
        let samples = motion.channels.iter().map(|c| c.samples.len()).sum();
        let budget = self.options.sandbox.fuel_for(samples);
        let memory = self.options.sandbox.memory_bytes;
        let warm = plugin.idle.lock().expect("no panics while held").pop();
        let Warm { mut store, effect } = match warm {
            Some(warm) => {
                self.idle_total.fetch_sub(1, Ordering::Relaxed);
                warm
            }
            None => {
                let mut store = self.store(budget);
                let effect = plugin
                    .pre
                    .instantiate(&mut store)
                    .map_err(|e| fail(classify(e, &store, budget, memory)))?;
                Warm { store, effect }
            }
        };
        store.set_fuel(budget).expect("fuel is enabled");
        store.data_mut().cap.hit = false;
        let result = effect.apply(&mut store, params, motion);
        let result = result.map_err(|e| fail(classify(e, &store, budget, memory)))?;
        let refused = |m: String| fail(PluginErrorKind::Refused(plugin_text(&m)));
        let out = result.map_err(refused)?;
        check_output(&plugin.spec, motion, &out).map_err(fail)?;
        *motion = out;
        let used = CallUse {
            fuel: budget - store.get_fuel().expect("fuel is enabled"),
            fuel_budget: budget,
            memory_bytes: store.data().cap.peak,
            memory_cap: memory,
        };
        let mut idle = plugin.idle.lock().expect("no panics while held");
        if idle.len() < IDLE_INSTANCES && self.idle_total.load(Ordering::Relaxed) < IDLE_TOTAL {
            self.idle_total.fetch_add(1, Ordering::Relaxed);
            idle.push(Warm { store, effect });
        }
        Ok(used)
    }

    fn store(&self, fuel: u64) -> Store<CallState> {
        let state = CallState {
            cap: MemoryCap {
                limit: self.options.sandbox.memory_bytes,
                hit: false,
                peak: 0,
            },
            panic: None,
        };
        let mut store = Store::new(&self.engine, state);
        store.limiter(|s| &mut s.cap);
        store.set_fuel(fuel).expect("fuel is enabled");
        store
    }

    /// Compiles wasm to a component, through the cache when there is one: the component, and
    /// whether it came from the cache.
    fn compile(&self, wasm: &[u8]) -> Result<(Component, bool), PluginErrorKind> {
        if let Some(component) = self.cached(wasm) {
            return Ok((component, true));
        }
        self.compile_fresh(wasm).map(|c| (c, false))
    }

    /// The cached component of `wasm`, if the cache has a sound one.
    fn cached(&self, wasm: &[u8]) -> Option<Component> {
        let cache = self.cache.as_ref()?;
        // Read into memory rather than mapped, so another process replacing or truncating the
        // file cannot pull pages out from under running code; the hash is of these bytes.
        let file = cache.read(&self.cache_key(wasm), adverb_limits::MAX_COMPILED_BYTES)?;
        let artifact = verified(&file)?;
        // SAFETY: the bytes are what `Component::serialize` of this very engine build (the
        // key includes the engine's compatibility hash) wrote into a folder only this user
        // can write, read through a handle that nobody else can swap (`CacheDir`), and their
        // SHA-256 matches, so they are not damaged; wasmtime still refuses an incompatible or
        // foreign artifact.
        unsafe { Component::deserialize(&self.engine, artifact) }.ok()
    }

    /// Compiles `wasm` and writes it to the cache (a cache that cannot be written only costs
    /// time, so that is not an error).
    fn compile_fresh(&self, wasm: &[u8]) -> Result<Component, PluginErrorKind> {
        let bytes = componentize(wasm)?;
        let component = Component::new(&self.engine, &bytes)
            .map_err(|e| PluginErrorKind::Invalid(format!("{e:#}")))?;
        if let Some(cache) = &self.cache
            && let Ok(artifact) = component.serialize()
        {
            let mut file = Sha256::digest(&artifact).to_vec();
            file.extend(artifact);
            let _ = cache.write(&self.cache_key(wasm), &file);
        }
        Ok(component)
    }

    fn cache_key(&self, wasm: &[u8]) -> String {
        let digest = Sha256::digest(wasm);
        let mut hasher = std::collections::hash_map::DefaultHasher::new();
        self.engine
            .precompile_compatibility_hash()
            .hash(&mut hasher);
        let hex: String = digest.iter().take(16).map(|b| format!("{b:02x}")).collect();
        format!("{hex}-{:016x}.cwasm", hasher.finish())
    }
}

/// The compiled artifact of a cache file (its SHA-256, then the artifact), if the hash matches.
fn verified(file: &[u8]) -> Option<&[u8]> {
    let (digest, artifact) = file.split_at_checked(32)?;
    (Sha256::digest(artifact).as_slice() == digest).then_some(artifact)
}

/// A component as is; a core module (what `cargo build --target wasm32-unknown-unknown` makes
/// of an adverb-plugin crate) wrapped into a component from the type information the SDK
/// embeds.
fn componentize(wasm: &[u8]) -> Result<Vec<u8>, PluginErrorKind> {
    const CORE_VERSION: [u8; 4] = [1, 0, 0, 0];
    if wasm.len() < 8 || &wasm[..4] != b"\0asm" {
        return Err(PluginErrorKind::Invalid("not a WebAssembly file".into()));
    }
    if wasm[4..8] != CORE_VERSION {
        return Ok(wasm.to_vec());
    }
    // wit-component reads the module's sections trusting them: a truncated module made its
    // metadata reader panic. Validated first, a damaged module is an error, never a crash.
    if let Err(e) = wasmparser::Validator::new().validate_all(wasm) {
        return Err(PluginErrorKind::Invalid(format!(
            "not a valid WebAssembly module: {e}"
        )));
    }
    wit_component::ComponentEncoder::default()
        .module(wasm)
        .and_then(|e| e.validate(true).encode())
        .map_err(|e| PluginErrorKind::Invalid(format!("could not make a component of this core module (was it built with adverb-plugin?): {e:#}")))
}

fn classify(
    error: wasmtime::Error,
    store: &Store<CallState>,
    budget: u64,
    memory: usize,
) -> PluginErrorKind {
    let panic = store.data().panic.as_deref();
    // A wasm32 plugin cannot even ask for more than 2 GiB at once: Rust refuses the allocation
    // with a "capacity overflow" panic before any memory grows. That is the cap all the same.
    if store.data().cap.hit || panic.is_some_and(|m| m.contains("capacity overflow")) {
        return PluginErrorKind::MemoryCap {
            limit_mib: memory >> 20,
        };
    }
    if let Some(message) = panic {
        return PluginErrorKind::Panicked(message.to_string());
    }
    match error.downcast_ref::<Trap>() {
        Some(Trap::OutOfFuel) => PluginErrorKind::OutOfFuel { budget },
        Some(trap) => PluginErrorKind::Trap(trap.to_string()),
        None => PluginErrorKind::Trap(format!("{error:#}")),
    }
}

/// A plugin's own message as the user sees it: control characters (ANSI colours, bells) shown
/// as `?`, at most [`MAX_PLUGIN_MESSAGE`] bytes.
fn plugin_text(message: &str) -> String {
    let mut out: String = message
        .chars()
        .map(|c| if c.is_control() && c != '\n' { '?' } else { c })
        .collect();
    if out.len() > MAX_PLUGIN_MESSAGE {
        let mut end = MAX_PLUGIN_MESSAGE;
        while !out.is_char_boundary(end) {
            end -= 1;
        }
        out.truncate(end);
        out.push_str(&format!("… ({} bytes in all)", message.len()));
    }
    out
}

/// The rules every result obeys: the input's channels in order, one length for all channels
/// (and the speed bytes), the input's rate unless the spec allows a change, finite samples.
fn check_output(spec: &EffectSpec, input: &Motion, out: &Motion) -> Result<(), PluginErrorKind> {
    let names = |m: &Motion| {
        m.channels
            .iter()
            .map(|c| c.name.clone())
            .collect::<Vec<_>>()
    };
    if names(input) != names(out) {
        return Err(PluginErrorKind::BadShape(format!(
            "channels {:?}, expected {:?}",
            names(out),
            names(input)
        )));
    }
    let frames = out.frames();
    if let Some(c) = out.channels.iter().find(|c| c.samples.len() != frames) {
        return Err(PluginErrorKind::BadShape(format!(
            "channel `{}` has {} frames, `{}` has {frames}",
            c.name,
            c.samples.len(),
            out.channels[0].name
        )));
    }
    if let Some(speed) = &out.speed
        && speed.len() != frames
    {
        return Err(PluginErrorKind::BadShape(format!(
            "{} speed bytes for {frames} frames",
            speed.len()
        )));
    }
    if let Some(speed) = &out.speed
        && let Some(frame) = speed.iter().position(|&s| s > MAX_SPEED_BYTE)
    {
        return Err(PluginErrorKind::BadShape(format!(
            "speed byte {} at frame {frame} (the RCB-1 takes 0..={MAX_SPEED_BYTE})",
            speed[frame]
        )));
    }
    if let Some(durations) = &out.durations {
        if durations.len() != frames {
            return Err(PluginErrorKind::BadShape(format!(
                "{} durations for {frames} frames",
                durations.len()
            )));
        }
        let range = adverb_limits::FRAME_S;
        if let Some(frame) = durations
            .iter()
            .position(|&d| !range.contains(&f64::from(d)))
        {
            return Err(PluginErrorKind::BadShape(format!(
                "frame {frame} lasts {} s (outside {}..={} s)",
                durations[frame],
                range.start(),
                range.end()
            )));
        }
    }
    if !adverb_limits::RATE_HZ.contains(&out.rate_hz) {
        let range = adverb_limits::RATE_HZ;
        return Err(PluginErrorKind::BadShape(format!(
            "frame rate {} Hz (outside {}..={} Hz)",
            out.rate_hz,
            range.start(),
            range.end()
        )));
    }
    if out.rate_hz != input.rate_hz && !spec.changes_rate {
        return Err(PluginErrorKind::BadShape(format!(
            "frame rate {} Hz instead of {} Hz (its spec does not say `changes_rate = true`)",
            out.rate_hz, input.rate_hz
        )));
    }
    for c in &out.channels {
        // Count non-finite samples (all-ones exponent) branch-free, so the scan vectorises; look
        // for the first one only when there is one.
        let bad: u32 = c
            .samples
            .iter()
            .map(|s| u32::from(s.to_bits() & 0x7f80_0000 == 0x7f80_0000))
            .sum();
        if bad > 0 {
            let frame = c
                .samples
                .iter()
                .position(|s| !s.is_finite())
                .expect("counted above");
            return Err(PluginErrorKind::NonFinite {
                channel: c.name.clone(),
                frame,
                value: c.samples[frame].to_string(),
            });
        }
    }
    Ok(())
}

fn to_wit_params(params: &Params) -> Vec<wit::Param> {
    params
        .iter()
        .map(|(name, value)| wit::Param {
            name: name.to_string(),
            value: match value {
                Value::Float(x) => wit::Value::Float(*x),
                Value::Int(x) => wit::Value::Int(*x),
                Value::Bool(x) => wit::Value::Boolean(*x),
                Value::Text(x) => wit::Value::Text(x.clone()),
                Value::FloatList(x) => wit::Value::FloatList(x.clone()),
            },
        })
        .collect()
}

fn to_v0_1_params(params: &Params) -> Vec<wit_v0_1::Param> {
    to_wit_params(params)
        .into_iter()
        .map(|p| wit_v0_1::Param {
            name: p.name,
            value: match p.value {
                wit::Value::Float(x) => wit_v0_1::Value::Float(x),
                wit::Value::Int(x) => wit_v0_1::Value::Int(x),
                wit::Value::Boolean(x) => wit_v0_1::Value::Boolean(x),
                wit::Value::Text(x) => wit_v0_1::Value::Text(x),
                wit::Value::FloatList(x) => wit_v0_1::Value::FloatList(x),
            },
        })
        .collect()
}

/// A motion moved from one binding's record to another's: every contract version generates
/// its own `motion` and `channel` types of the same fields. `$field: $value` are the fields
/// the target has beyond rate, channels and speed.
macro_rules! convert_motion {
    ($m:ident => $($motion:ident)::+, $($channel:ident)::+ $(, $field:ident: $value:expr)*) => {
        $($motion)::+ {
            rate_hz: $m.rate_hz,
            channels: $m
                .channels
                .into_iter()
                .map(|c| $($channel)::+ {
                    name: c.name,
                    samples: c.samples,
                })
                .collect(),
            speed: $m.speed,
            $($field: $value,)*
        }
    };
}

fn into_wit_motion(m: Motion) -> wit::Motion {
    convert_motion!(m => wit::Motion, wit::Channel, durations: m.durations)
}

fn from_wit_motion(m: wit::Motion) -> Motion {
    convert_motion!(m => Motion, Channel, durations: m.durations)
}

/// A motion as v0.1 has it, and the durations it cannot carry.
fn into_v0_1_motion(m: Motion) -> (wit_v0_1::Motion, Option<Vec<f32>>) {
    let durations = m.durations;
    (
        convert_motion!(m => wit_v0_1::Motion, wit_v0_1::Channel),
        durations,
    )
}

fn from_v0_1_motion(m: wit_v0_1::Motion, durations: Option<Vec<f32>>) -> Motion {
    convert_motion!(m => Motion, Channel, durations: durations)
}

/// The durations of a v0.1 plugin's `frames` output frames, which it could not see: each is that
/// of the input frame at the same relative place (`j / (frames - 1)` of the way), so a plugin that
/// adds frames evenly (an interpolator) keeps a slow keyframe slow.
fn v0_1_durations(input: &[f32], frames: usize) -> Option<Vec<f32>> {
    if input.len() == frames {
        return Some(input.to_vec());
    }
    if input.is_empty() {
        // Frames made from none have no duration to take: the even rate.
        return None;
    }
    let last = (input.len() - 1) as f64;
    let span = frames.saturating_sub(1).max(1) as f64;
    Some(
        (0..frames)
            .map(|j| input[((j as f64 / span) * last).round() as usize])
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A v0.1 plugin's output frames take the durations of the input frames at the same
    /// relative place; frames made from none get none (the even rate).
    #[test]
    fn v0_1_durations_map_by_relative_place() {
        assert_eq!(v0_1_durations(&[0.2, 0.6], 2), Some(vec![0.2, 0.6]));
        // 3 -> 5 frames: j / 4 * 2 = 0, 0.5, 1, 1.5, 2, rounded half away from zero.
        assert_eq!(
            v0_1_durations(&[0.2, 0.6, 0.3], 5),
            Some(vec![0.2, 0.6, 0.6, 0.3, 0.3])
        );
        assert_eq!(v0_1_durations(&[0.2, 0.6, 0.3], 1), Some(vec![0.2]));
        assert_eq!(v0_1_durations(&[], 4), None);
    }
}
