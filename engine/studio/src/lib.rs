//! adverb studio: one local web page over the whole system. Pick a motion, build its adverb
//! chain from controls its effect specs generate, see the signals and the robot change while a
//! control moves, talk to the robot and watch its mood, edit its rules, run the golden cases,
//! and play the result on the robot.
//!
//! | module | holds |
//! |---|---|
//! | [`autosave`] | the session on disk: the editor, its history, uploads, the conversation |
//! | [`history`] | undo and redo, one step per gesture |
//! | [`outbox`] | each tab's outgoing messages, a queue bounded by bytes |
//! | [`protocol`] | every message between the page and the session, as typed enums |
//! | [`session`] | the one session every tab shares: motion, chain, conversation, robot |
//! | [`web`] | axum: the embedded page, the upload, the WebSocket, the Host/token/Origin guard |
//! | [`wire`] | parameter values as JSON, and the binary frames the signals travel in |
//!
//! The session runs on the caller's thread (it borrows the loaded effects and owns the chat
//! session and with it the performer); the web side runs on a tokio runtime of its own and
//! hands it [`session::Request`]s. A chain therefore runs in the real WebAssembly host, server
//! side, exactly as `adverb apply` runs it.

pub mod autosave;
pub mod balance;
pub mod history;
pub mod keys;
pub mod outbox;
pub mod protocol;
pub mod session;
pub mod web;
pub mod wire;

use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::Duration;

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
    /// The operating system's random source gave no token.
    #[error("reading the operating system's random source for a token: {0}")]
    Random(String),
}

/// A random token of 128 bits from the operating system's random source, hex.
pub fn new_token() -> Result<String, StudioError> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| StudioError::Random(e.to_string()))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Whether `token` may guard a studio: long enough to be guessed by no one, and made only of
/// characters an address and a cookie carry as they are.
pub fn check_token(token: &str) -> Result<(), String> {
    if token.len() < MIN_TOKEN_CHARS {
        return Err(format!(
            "a token needs at least {MIN_TOKEN_CHARS} characters (this one has {}); leave \
             --token out for a random one",
            token.len()
        ));
    }
    if let Some(c) = token
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || "-_.~".contains(*c)))
    {
        return Err(format!(
            "a token takes letters, digits and - _ . ~ only, not {c:?}"
        ));
    }
    Ok(())
}

/// The shortest token [`check_token`] takes.
pub const MIN_TOKEN_CHARS: usize = 16;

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

/// How long a connection may take to send a request's headers. A client that sends them a
/// byte at a time (slowloris) is cut off after it, so it cannot hold connections forever.
pub const HEADER_TIMEOUT: Duration = Duration::from_secs(5);

/// Serves `session` on `addr` until `stop` is set: binds (port 0 picks a free one), calls
/// `ready` with the address bound, then runs the session on this thread. Every request
/// needs `token` when there is one (`None` only when the user asked for no token).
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
    raise_open_files_limit();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("studio-web")
        .enable_all()
        .build()
        .map_err(StudioError::Runtime)?;
    let (tx, rx) = mpsc::channel();
    let router = web::router(web::Guard::new(bound, token), tx);
    let listener = runtime
        .block_on(async { tokio::net::TcpListener::from_std(listener) })
        .map_err(|source| StudioError::Listen { addr, source })?;
    runtime.spawn(accept(listener, router));
    ready(bound);
    session.run(&rx, stop);
    runtime.shutdown_background();
    Ok(session)
}

/// Takes connections and serves each over HTTP/1.1 (upgrades to WebSocket included), with
/// [`HEADER_TIMEOUT`] on every request's headers.
async fn accept(listener: tokio::net::TcpListener, router: axum::Router) {
    use hyper_util::rt::{TokioIo, TokioTimer};
    loop {
        let stream = match listener.accept().await {
            // Without TCP_NODELAY a small result written right after a small chain message
            // waits for the page's next packet (Nagle): 16 ms on every drag step.
            Ok((stream, _)) => {
                let _ = stream.set_nodelay(true);
                stream
            }
            Err(_) => {
                // Out of file descriptors, say: wait for connections to end.
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        let service = hyper_util::service::TowerToHyperService::new(router.clone());
        tokio::spawn(async move {
            let connection = hyper::server::conn::http1::Builder::new()
                .timer(TokioTimer::new())
                .header_read_timeout(HEADER_TIMEOUT)
                .serve_connection(TokioIo::new(stream), service)
                .with_upgrades();
            let _ = connection.await;
        });
    }
}

/// Lifts this process's limit on open files to what the system allows it: each tab and each
/// half-open connection holds one until [`HEADER_TIMEOUT`] frees it.
fn raise_open_files_limit() {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit and setrlimit only read and write the struct passed to them.
    unsafe {
        if libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) == 0 && limit.rlim_cur < limit.rlim_max
        {
            limit.rlim_cur = limit.rlim_max;
            libc::setrlimit(libc::RLIMIT_NOFILE, &limit);
        }
    }
}
