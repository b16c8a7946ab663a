//! adverb studio: one local web page over the whole system. Pick a motion, build its adverb
//! chain from controls its effect specs generate, see the signals and the robot change while a
//! control moves, talk to the robot and watch its mood, edit its rules, run the golden cases,
//! and play the result on the robot.
//!
//! | module | holds |
//! |---|---|
//! | [`protocol`] | every message between the page and the session, as typed enums |
//! | [`session`] | the one session every tab shares: motion, chain, conversation, robot |
//! | [`web`] | axum: the embedded page, the WebSocket, the Host/token/Origin guard |
//! | [`wire`] | parameter values as JSON, and the binary frames the signals travel in |
//!
//! The session runs on the caller's thread (it borrows the loaded effects and owns the chat
//! session and with it the performer); the web side runs on a tokio runtime of its own and
//! hands it [`session::Request`]s. A chain therefore runs in the real WebAssembly host, server
//! side, exactly as `adverb apply` runs it.

pub mod protocol;
pub mod session;
pub mod web;
pub mod wire;

use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;

pub use session::{Folders, Session};

/// Why the studio could not start.
#[derive(Debug, thiserror::Error)]
pub enum StudioError {
    /// The address could not be listened on.
    #[error("listening on {addr}: {source}")]
    Listen {
        addr: SocketAddr,
        #[source]
        source: std::io::Error,
    },
    /// The runtime for the web side did not start.
    #[error("starting the web server: {0}")]
    Runtime(#[source] std::io::Error),
}

/// A random token of 128 bits, hex, for a studio that listens beyond loopback.
pub fn new_token() -> String {
    format!("{:016x}{:016x}", fastrand::u64(..), fastrand::u64(..))
}

/// The address to open: with the token in it when there is one.
pub fn url(addr: SocketAddr, token: Option<&str>) -> String {
    let host = if addr.ip().is_unspecified() {
        format!("127.0.0.1:{}", addr.port())
    } else {
        addr.to_string()
    };
    match token {
        Some(t) => format!("http://{host}/?token={t}"),
        None => format!("http://{host}/"),
    }
}

/// Serves `session` on `addr` until `stop` is set: binds (port 0 picks a free one), calls
/// `ready` with the address bound, then runs the session on this thread. A listen address
/// beyond loopback needs a `token`.
pub fn serve<'e>(
    mut session: Session<'e>,
    addr: SocketAddr,
    token: Option<String>,
    stop: &AtomicBool,
    ready: impl FnOnce(SocketAddr),
) -> Result<Session<'e>, StudioError> {
    let listener =
        TcpListener::bind(addr).map_err(|source| StudioError::Listen { addr, source })?;
    let bound = listener
        .local_addr()
        .map_err(|source| StudioError::Listen { addr, source })?;
    listener
        .set_nonblocking(true)
        .map_err(|source| StudioError::Listen { addr, source })?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("studio-web")
        .enable_all()
        .build()
        .map_err(StudioError::Runtime)?;
    let (tx, rx) = mpsc::channel();
    let router = web::router(web::Guard::for_addr(bound, token), tx);
    let listener = runtime
        .block_on(async { tokio::net::TcpListener::from_std(listener) })
        .map_err(|source| StudioError::Listen { addr, source })?;
    runtime.spawn(async move {
        if let Err(e) = axum::serve(listener, router).await {
            eprintln!("studio: the web server stopped: {e}");
        }
    });
    ready(bound);
    session.run(&rx, stop);
    runtime.shutdown_background();
    Ok(session)
}
