//! The HTTP side: the page and its files (embedded), and one WebSocket per tab. Every request
//! passes [`Guard`]: the Host must be the one the studio listens on (a web page elsewhere cannot
//! reach a loopback studio through DNS rebinding), the token must match when the studio listens
//! beyond loopback, and a WebSocket's Origin must be the page's own.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::Sender;

use axum::Router;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, Request as HttpRequest, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

use crate::protocol::ClientMessage;
use crate::session::{Out, Request};

/// Who may use the studio.
#[derive(Debug, Clone)]
pub struct Guard {
    /// The Host header values accepted (`127.0.0.1:8737`, `localhost:8737`, …); empty: any.
    pub hosts: Vec<String>,
    /// The token every request must carry (as `?token=` or the cookie the page gets), when the
    /// studio listens beyond loopback.
    pub token: Option<String>,
}

const COOKIE: &str = "adverb_studio_token";

impl Guard {
    /// A guard for `addr`: loopback needs only the right Host; anything else a token.
    pub fn for_addr(addr: SocketAddr, token: Option<String>) -> Guard {
        let port = addr.port();
        let hosts = if addr.ip().is_loopback() {
            vec![
                format!("127.0.0.1:{port}"),
                format!("localhost:{port}"),
                format!("[::1]:{port}"),
            ]
        } else {
            Vec::new()
        };
        Guard { hosts, token }
    }

    /// Why a request is refused, if it is.
    fn refuse(&self, headers: &HeaderMap, query: Option<&str>) -> Option<&'static str> {
        let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
        if !self.hosts.is_empty() && !host.is_some_and(|h| self.hosts.iter().any(|x| x == h)) {
            return Some("wrong Host: open the address adverb studio printed");
        }
        if let Some(token) = &self.token {
            let from_query = query
                .into_iter()
                .flat_map(|q| q.split('&'))
                .filter_map(|kv| kv.strip_prefix("token="));
            let from_cookie = headers
                .get_all(header::COOKIE)
                .iter()
                .filter_map(|c| c.to_str().ok())
                .flat_map(|c| c.split(';'))
                .filter_map(|kv| kv.trim().strip_prefix(COOKIE)?.strip_prefix('='));
            if !from_query.chain(from_cookie).any(|t| same(t, token)) {
                return Some("this studio needs its token: open the full address it printed");
            }
        }
        None
    }
}

/// Compares without stopping at the first difference, so timing tells nothing of the token.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len()
        && a.bytes()
            .zip(b.bytes())
            .fold(0, |acc, (x, y)| acc | (x ^ y))
            == 0
}

#[derive(Clone)]
struct App {
    guard: Arc<Guard>,
    session: Sender<Request>,
    tabs: Arc<AtomicU64>,
}

/// The router: `/` the page, `/assets/…` its files, `/ws` the session.
pub fn router(guard: Guard, session: Sender<Request>) -> Router {
    let app = App {
        guard: Arc::new(guard),
        session,
        tabs: Arc::new(AtomicU64::new(0)),
    };
    Router::new()
        .route("/", get(index))
        .route("/assets/{*file}", get(asset))
        .route("/ws", get(socket))
        .layer(middleware::from_fn_with_state(app.clone(), guard_layer))
        .with_state(app)
}

async fn guard_layer(State(app): State<App>, request: HttpRequest, next: Next) -> Response {
    if let Some(why) = app.guard.refuse(request.headers(), request.uri().query()) {
        return (StatusCode::FORBIDDEN, why).into_response();
    }
    next.run(request).await
}

/// The files of the page, embedded at build time (`assets/`). The page uses no library: its
/// plots and its 3D figure are drawn on plain canvases, so nothing is fetched or vendored.
const ASSETS: &[(&str, &str, &[u8])] = &[
    (
        "app.js",
        "text/javascript",
        include_bytes!("../assets/app.js"),
    ),
    (
        "style.css",
        "text/css",
        include_bytes!("../assets/style.css"),
    ),
];

/// Scripts come only from the studio itself, and connect only back to it.
const POLICY: &str = "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; connect-src 'self'";

async fn index(State(app): State<App>, request: HttpRequest) -> Response {
    let mut response = (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CONTENT_SECURITY_POLICY, POLICY),
            (header::CACHE_CONTROL, "no-store"),
        ],
        include_str!("../assets/index.html"),
    )
        .into_response();
    // The token from the address becomes a cookie, so the page's own requests carry it.
    if let Some(token) = &app.guard.token
        && request.uri().query().is_some()
        && let Ok(v) = HeaderValue::from_str(&format!(
            "{COOKIE}={token}; Path=/; HttpOnly; SameSite=Strict"
        ))
    {
        response.headers_mut().insert(header::SET_COOKIE, v);
    }
    response
}

async fn asset(Path(file): Path<String>) -> Response {
    match ASSETS.iter().find(|(name, _, _)| *name == file) {
        Some((_, kind, bytes)) => (
            [
                (header::CONTENT_TYPE, *kind),
                (header::CACHE_CONTROL, "no-cache"),
            ],
            *bytes,
        )
            .into_response(),
        None => (StatusCode::NOT_FOUND, "no such file").into_response(),
    }
}

async fn socket(State(app): State<App>, headers: HeaderMap, ws: WebSocketUpgrade) -> Response {
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
    let origin = headers.get(header::ORIGIN).and_then(|h| h.to_str().ok());
    let own = host.map(|h| format!("http://{h}"));
    if origin.is_none() || origin.map(str::to_string) != own {
        return (
            StatusCode::FORBIDDEN,
            "the WebSocket must come from the studio's own page",
        )
            .into_response();
    }
    let limit = adverb_limits::MAX_UPLOAD_BYTES + (64 << 10);
    ws.max_message_size(limit)
        .max_frame_size(limit)
        .on_upgrade(move |socket| tab(app, socket))
}

/// One tab's WebSocket: its messages to the session, the session's to it.
async fn tab(app: App, mut socket: WebSocket) {
    let id = app.tabs.fetch_add(1, Ordering::Relaxed) + 1;
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    if app.session.send(Request::Open(id, tx)).is_err() {
        return;
    }
    loop {
        tokio::select! {
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Text(text))) => {
                    let message = ClientMessage::parse(text.as_str());
                    if app.session.send(Request::Message(id, message)).is_err() {
                        break;
                    }
                }
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                Some(Ok(_)) => {}
            },
            outgoing = rx.recv() => {
                let Some(out) = outgoing else { break };
                let message = match out {
                    Out::Text(t) => Message::Text(t.into()),
                    Out::Binary(b) => Message::Binary(b.into()),
                };
                if socket.send(message).await.is_err() {
                    break;
                }
            }
        }
    }
    let _ = app.session.send(Request::Close(id));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(host: &str, cookie: Option<&str>) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::HOST, host.parse().unwrap());
        if let Some(c) = cookie {
            h.insert(header::COOKIE, c.parse().unwrap());
        }
        h
    }

    #[test]
    fn loopback_takes_only_its_own_host() {
        let g = Guard::for_addr("127.0.0.1:8737".parse().unwrap(), None);
        assert!(g.refuse(&headers("127.0.0.1:8737", None), None).is_none());
        assert!(g.refuse(&headers("localhost:8737", None), None).is_none());
        assert!(
            g.refuse(&headers("evil.example:8737", None), None)
                .is_some()
        );
    }

    #[test]
    fn beyond_loopback_every_request_needs_the_token() {
        let g = Guard::for_addr("0.0.0.0:8737".parse().unwrap(), Some("s3cret".into()));
        let h = headers("192.168.1.5:8737", None);
        assert!(g.refuse(&h, None).is_some());
        assert!(g.refuse(&h, Some("token=wrong")).is_some());
        assert!(g.refuse(&h, Some("a=1&token=s3cret")).is_none());
        let c = headers("192.168.1.5:8737", Some("x=1; adverb_studio_token=s3cret"));
        assert!(g.refuse(&c, None).is_none());
    }
}
