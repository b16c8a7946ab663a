//! What every simulator shares: the pseudo-terminal a host opens as it would the robot's cable,
//! and the thread behind its master side, stopped when the simulator is dropped.

use std::io;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use serialport::{SerialPort, TTYPort};

/// A pseudo-terminal pair: the master side, which reads with a short timeout (so the thread
/// sees a stop quickly), and the slave side's device path for the host.
pub(crate) fn pair() -> io::Result<(TTYPort, String)> {
    let (mut master, slave) = TTYPort::pair().map_err(io::Error::from)?;
    let path = slave
        .name()
        .ok_or_else(|| io::Error::other("the pseudo-terminal has no device path"))?;
    // The simulator does not hold the slave side open: the host opens it by path, and an
    // exclusive open by the host must not be blocked by a second opener.
    drop(slave);
    master
        .set_timeout(Duration::from_millis(2))
        .map_err(io::Error::from)?;
    Ok((master, path))
}

/// A simulator's thread and its stop flag.
pub(crate) struct Worker {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<io::Result<()>>>,
}

impl Worker {
    /// Starts `run` on a thread called `name`; `run` ends when `stop` is set.
    pub(crate) fn start(
        name: &str,
        stop: Arc<AtomicBool>,
        run: impl FnOnce() -> io::Result<()> + Send + 'static,
    ) -> io::Result<Worker> {
        let thread = std::thread::Builder::new().name(name.into()).spawn(run)?;
        Ok(Worker {
            stop,
            thread: Some(thread),
        })
    }

    /// True while the thread runs.
    pub(crate) fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Stops the thread and waits for it; what it ended with.
    pub(crate) fn shutdown(&mut self) -> io::Result<()> {
        self.stop.store(true, Ordering::Relaxed);
        match self.thread.take() {
            Some(t) => t
                .join()
                .unwrap_or_else(|_| Err(io::Error::other("simulator thread panicked"))),
            None => Ok(()),
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}
