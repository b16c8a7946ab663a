//! The HTTP side: the page and its files (embedded), the upload, and one WebSocket per tab.
//! Every request passes [`Guard`]: the Host must be the one the studio listens on (a web page
//! elsewhere cannot reach a loopback studio through DNS rebinding), the token must match (on
//! loopback too: another user of the machine reaches loopback as well), and a WebSocket's
//! Origin must be the page's own.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::Sender;
use std::time::Duration;

use axum::Router;
use axum::body::Body;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, Query, Request as HttpRequest, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use http_body_util::BodyExt as _;

use crate::outbox::{self, Out};
use crate::protocol::{ClientMessage, UploadAnswer};
use crate::session::{Request, Upload};

/// Who may use the studio.
#[derive(Debug, Clone)]
pub struct Guard {
    /// The Host header values accepted (`127.0.0.1:8737`, `localhost:8737`, …); empty: any.
    pub hosts: Vec<String>,
    /// The token every request must carry (as `?token=` or the cookie the page gets); `None`
    /// only when the user asked for no token.
    pub token: Option<String>,
    /// The cookie's name: one per port, so two studios on one machine keep their own.
    pub cookie: String,
}

/// The largest message a tab may send over its WebSocket (a chain, the rules, a line): files
/// come over [`upload`], so nothing larger is needed.
pub const MAX_MESSAGE_BYTES: usize = 4 << 20;

/// How long an upload may wait for its next bytes.
pub const BODY_TIMEOUT: Duration = Duration::from_secs(10);

impl Guard {
    /// A guard for `addr`: on loopback only its own names as Host, beyond it any.
    pub fn new(addr: SocketAddr, token: Option<String>) -> Guard {
        let port = addr.port();
        let mut hosts = Vec::new();
        if addr.ip().is_loopback() {
            hosts.push(addr.to_string());
            if matches!(addr.ip().to_string().as_str(), "127.0.0.1" | "::1") {
                hosts.push(format!("localhost:{port}"));
            }
        }
        Guard {
            hosts,
            token,
            cookie: format!("adverb_studio_{port}"),
        }
    }

    /// Why a request is refused, if it is.
    fn refuse(&self, headers: &HeaderMap, query: Option<&str>) -> Option<&'static str> {
        let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
        if !self.hosts.is_empty() && !host.is_some_and(|h| self.hosts.iter().any(|x| x == h)) {
            return Some("wrong Host: open the address adverb studio printed");
        }
        if let Some(token) = &self.token
            && !self.carries(token, headers, query)
        {
            return Some("this studio needs its token: open the full address it printed");
        }
        None
    }

    /// Whether the request carries `token`, in its address or its cookie.
    fn carries(&self, token: &str, headers: &HeaderMap, query: Option<&str>) -> bool {
        let from_query = query
            .into_iter()
            .flat_map(|q| q.split('&'))
            .filter_map(|kv| kv.strip_prefix("token="));
        let from_cookie = headers
            .get_all(header::COOKIE)
            .iter()
            .filter_map(|c| c.to_str().ok())
            .flat_map(|c| c.split(';'))
            .filter_map(|kv| {
                kv.trim()
                    .strip_prefix(self.cookie.as_str())?
                    .strip_prefix('=')
            });
        from_query.chain(from_cookie).any(|t| same(t, token))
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
        .route("/upload", post(upload))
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
            "{}={token}; Path=/; HttpOnly; SameSite=Strict",
            app.guard.cookie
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
    ws.max_message_size(MAX_MESSAGE_BYTES)
        .max_frame_size(MAX_MESSAGE_BYTES)
        .on_upgrade(move |socket| tab(app, socket))
}

/// One tab's WebSocket: its messages to the session, the session's to it (from a queue
/// bounded by bytes: a tab that does not read is closed, not buffered for).
async fn tab(app: App, mut socket: WebSocket) {
    let id = app.tabs.fetch_add(1, Ordering::Relaxed) + 1;
    let (outbox, mut inbox) = outbox::queue();
    if app.session.send(Request::Open(id, outbox)).is_err() {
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
            outgoing = inbox.recv() => {
                let Some(out) = outgoing else { break };
                inbox.sent(&out);
                let message = match out {
                    Out::Text(t) => Message::Text(t.into()),
                    Out::Binary(b) => Message::Binary(b.into()),
                };
                tokio::select! {
                    sent = socket.send(message) => if sent.is_err() { break },
                    () = inbox.dropped() => break,
                }
            }
        }
    }
    let _ = app.session.send(Request::Close(id));
}

/// `POST /upload?name=FILE&format=FORMAT`: a file for the bench, its bytes as the body (not
/// JSON-escaped inside a WebSocket message). Read as it arrives, at most
/// [`adverb_limits::MAX_UPLOAD_BYTES`], each part within [`BODY_TIMEOUT`]; answered with what
/// the session made of it ([`UploadAnswer`]).
async fn upload(
    State(app): State<App>,
    Query(query): Query<UploadQuery>,
    request: HttpRequest<Body>,
) -> Response {
    let limit = adverb_limits::MAX_UPLOAD_BYTES;
    let refuse = |status: StatusCode, message: String| {
        let answer = UploadAnswer {
            file: query.name.clone(),
            line: None,
            message: Some(message),
        };
        (status, axum::Json(answer)).into_response()
    };
    if let Some(length) = request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok()?.parse::<u64>().ok())
        && length > limit as u64
    {
        return refuse(StatusCode::PAYLOAD_TOO_LARGE, too_large(length, limit));
    }
    let mut body = request.into_body();
    let mut bytes = Vec::new();
    loop {
        match tokio::time::timeout(BODY_TIMEOUT, body.frame()).await {
            Err(_) => {
                let message = format!(
                    "the upload stopped: no data for {} s",
                    BODY_TIMEOUT.as_secs()
                );
                return refuse(StatusCode::REQUEST_TIMEOUT, message);
            }
            Ok(None) => break,
            Ok(Some(Err(e))) => return refuse(StatusCode::BAD_REQUEST, e.to_string()),
            Ok(Some(Ok(frame))) => {
                if let Ok(data) = frame.into_data() {
                    if bytes.len() + data.len() > limit {
                        let seen = (bytes.len() + data.len()) as u64;
                        return refuse(StatusCode::PAYLOAD_TOO_LARGE, too_large(seen, limit));
                    }
                    bytes.extend_from_slice(&data);
                }
            }
        }
    }
    let Ok(text) = String::from_utf8(bytes) else {
        return refuse(
            StatusCode::UNPROCESSABLE_ENTITY,
            "not UTF-8 text: a motion file is text (CSV, .scr, BVH)".into(),
        );
    };
    let (tx, rx) = tokio::sync::oneshot::channel();
    let sent = app.session.send(Request::Upload(Upload {
        name: query.name.clone(),
        format: query.format.clone(),
        text,
        answer: tx,
    }));
    match (sent, rx.await) {
        (Ok(()), Ok(answer)) => {
            let status = if answer.message.is_none() {
                StatusCode::OK
            } else {
                StatusCode::UNPROCESSABLE_ENTITY
            };
            (status, axum::Json(answer)).into_response()
        }
        _ => refuse(
            StatusCode::SERVICE_UNAVAILABLE,
            "the studio is shutting down".into(),
        ),
    }
}

/// What an upload says of itself.
#[derive(serde::Deserialize)]
struct UploadQuery {
    name: String,
    #[serde(default)]
    format: Option<String>,
}

fn too_large(bytes: u64, limit: usize) -> String {
    format!(
        "{:.1} MiB is larger than the {} MiB upload limit: give the file to the studio with \
         --motions DIR instead",
        bytes as f64 / f64::from(1 << 20),
        limit >> 20
    )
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
        let g = Guard::new("127.0.0.1:8737".parse().unwrap(), None);
        assert!(g.refuse(&headers("127.0.0.1:8737", None), None).is_none());
        assert!(g.refuse(&headers("localhost:8737", None), None).is_none());
        assert!(
            g.refuse(&headers("evil.example:8737", None), None)
                .is_some()
        );
        // Another loopback address is its own Host, as the printed address says.
        let other = Guard::new("127.0.0.2:8737".parse().unwrap(), None);
        assert!(
            other
                .refuse(&headers("127.0.0.2:8737", None), None)
                .is_none()
        );
        assert!(
            other
                .refuse(&headers("localhost:8737", None), None)
                .is_some()
        );
    }

    #[test]
    fn beyond_loopback_every_request_needs_the_token() {
        let g = Guard::new("0.0.0.0:8737".parse().unwrap(), Some("s3cret".into()));
        let h = headers("192.168.1.5:8737", None);
        assert!(g.refuse(&h, None).is_some());
        assert!(g.refuse(&h, Some("token=wrong")).is_some());
        assert!(g.refuse(&h, Some("a=1&token=s3cret")).is_none());
        let c = headers("192.168.1.5:8737", Some("x=1; adverb_studio_8737=s3cret"));
        assert!(g.refuse(&c, None).is_none());
    }
}
