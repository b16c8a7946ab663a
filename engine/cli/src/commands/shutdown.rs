//! One way for every long command to be asked to end: SIGINT (Ctrl-C), SIGTERM (a service
//! manager's stop) and SIGHUP (a closed terminal) all set [`STOP`], which `chat`, `studio`,
//! `sim` and `play` poll; each then ends as it does on its own (QUIT, the end of the input):
//! the conversation saved, the robot sent home, the simulator's log flushed. A second signal
//! while that runs ends the process at once. The exit status after a clean close is 128 + the
//! signal ([`status`]), as service managers expect.

use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, LazyLock, Once};

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::flag;

/// Set when a signal asked the command to end.
pub static STOP: LazyLock<Arc<AtomicBool>> = LazyLock::new(|| Arc::new(AtomicBool::new(false)));

/// The signal that asked (0: none).
static SIGNAL: LazyLock<Arc<AtomicUsize>> = LazyLock::new(|| Arc::new(AtomicUsize::new(0)));

/// Catches SIGINT, SIGTERM and SIGHUP (once; later calls do nothing).
pub fn catch_signals() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for signal in [SIGINT, SIGTERM, SIGHUP] {
            // Registered first, so it sees the flag as the signal before this one left it: a
            // second signal while the first one's shutdown runs ends the process.
            let forced = flag::register_conditional_shutdown(signal, 128 + signal, STOP.clone());
            let noted = flag::register_usize(signal, SIGNAL.clone(), signal as usize);
            let asked = flag::register(signal, STOP.clone());
            if let Some(e) = [forced, noted, asked].into_iter().find_map(Result::err) {
                eprintln!("note: signal {signal} cannot be caught ({e}); it ends adverb at once");
            }
        }
    });
}

/// Whether a signal has asked the command to end.
pub fn stopping() -> bool {
    STOP.load(Ordering::Relaxed)
}

/// What asked the command to end, in words (`Ctrl-C`, `SIGTERM`, `SIGHUP`).
pub fn cause() -> &'static str {
    match SIGNAL.load(Ordering::Relaxed) as i32 {
        SIGINT => "Ctrl-C",
        SIGTERM => "SIGTERM",
        SIGHUP => "SIGHUP",
        _ => "a signal",
    }
}

/// The exit status of a command that closed cleanly: 128 + the signal that asked it to end,
/// else success.
pub fn status() -> ExitCode {
    match SIGNAL.load(Ordering::Relaxed) {
        0 => ExitCode::SUCCESS,
        signal => ExitCode::from(u8::try_from(128 + signal).unwrap_or(u8::MAX)),
    }
}
