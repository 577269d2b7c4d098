//! The HTTP side: the page, its assets and the WebSocket, on a single-threaded tokio runtime
//! in a thread of its own (the caller's thread stays free: it waits, or runs a live run).

use std::net::{SocketAddr, TcpListener};
use std::path::PathBuf;
use std::sync::Arc;
use std::thread::JoinHandle;

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::http::{header, HeaderMap, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use blocksim_engine::{FileSystem, Registry};
use serde_json::Value;
use tokio::sync::{broadcast, oneshot, watch};

use crate::live::{LiveFeed, LiveShared};
use crate::worker::{Requests, Worker};
use crate::{GraphFn, ViewError, ViewOptions};

const INDEX_HTML: &str = include_str!("../assets/index.html");
const VIEW_JS: &str = include_str!("../assets/view.js");
const VIEW_CSS: &str = include_str!("../assets/view.css");
const UPLOT_JS: &str = include_str!("../assets/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("../assets/uPlot.min.css");
const UPLOT_LICENSE: &str = include_str!("../assets/uPlot.LICENSE");

/// What every request handler sees.
struct AppState {
    token: String,
    /// The `Host` header values we answer: the address we listen on, by number and by name.
    hosts: Vec<String>,
    results: watch::Receiver<Arc<String>>,
    requests: Option<Arc<Requests>>,
    live: Option<Arc<LiveShared>>,
}

/// A running view: its URL, and the threads behind it, stopped when it is dropped.
pub struct ViewServer {
    url: String,
    addr: SocketAddr,
    shutdown: Option<oneshot::Sender<()>>,
    server: Option<JoinHandle<()>>,
    worker: Option<(Arc<Requests>, JoinHandle<()>)>,
}

impl ViewServer {
    /// The page's address with its token: what the user opens.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// The address the server listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }
}

impl Drop for ViewServer {
    fn drop(&mut self) {
        if let Some((requests, worker)) = self.worker.take() {
            requests.stop();
            let _ = worker.join();
        }
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(server) = self.server.take() {
            let _ = server.join();
        }
    }
}

fn token() -> Result<String, ViewError> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| ViewError::Token(e.to_string()))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

fn bind(options: &ViewOptions) -> Result<TcpListener, ViewError> {
    let addr = SocketAddr::new(options.bind, options.port);
    let listener = TcpListener::bind(addr).map_err(|source| ViewError::Bind { addr, source })?;
    listener
        .set_nonblocking(true)
        .map_err(|source| ViewError::Bind { addr, source })?;
    Ok(listener)
}

pub(crate) fn start_view(
    file: PathBuf,
    registry: Registry,
    source: FileSystem,
    graph: GraphFn,
    options: ViewOptions,
) -> Result<ViewServer, ViewError> {
    let listener = bind(&options)?;
    let (results_tx, results_rx) = watch::channel(Arc::new(String::new()));
    let requests = Arc::new(Requests::default());
    let worker = Worker::new(
        file,
        registry,
        source,
        graph,
        options,
        Arc::clone(&requests),
        results_tx,
    );
    let worker = std::thread::Builder::new()
        .name("view-worker".into())
        .spawn(move || worker.serve())
        .map_err(|source| ViewError::Start {
            what: "worker thread",
            source,
        })?;
    let mut server = serve(listener, results_rx, Some(Arc::clone(&requests)), None)?;
    server.worker = Some((requests, worker));
    Ok(server)
}

pub(crate) fn start_live(
    title: String,
    plot: Option<blocksim_engine::load::spec::PlotSpec>,
    options: ViewOptions,
) -> Result<(ViewServer, LiveFeed), ViewError> {
    let listener = bind(&options)?;
    let panels = match plot {
        Some(plot) => Value::Array(
            plot.panels
                .iter()
                .map(|p| {
                    serde_json::json!({"title": p.title, "signals": p.signals, "ylabel": p.ylabel,
                                       "ylim": p.ylim, "labels": p.labels})
                })
                .collect(),
        ),
        None => Value::Null,
    };
    let shared = Arc::new(LiveShared::new(title, panels));
    // A live view has no re-run results: the channel stays empty.
    let (_, results_rx) = watch::channel(Arc::new(String::new()));
    let server = serve(listener, results_rx, None, Some(Arc::clone(&shared)))?;
    Ok((server, LiveFeed::new(shared)))
}

fn serve(
    listener: TcpListener,
    results: watch::Receiver<Arc<String>>,
    requests: Option<Arc<Requests>>,
    live: Option<Arc<LiveShared>>,
) -> Result<ViewServer, ViewError> {
    let addr = listener.local_addr().map_err(|source| ViewError::Start {
        what: "server (local address)",
        source,
    })?;
    let token = token()?;
    let port = addr.port();
    let mut hosts = vec![addr.to_string()];
    if addr.ip().is_loopback() {
        hosts.push(format!("localhost:{port}"));
    }
    let url = format!("http://{addr}/?token={token}");
    let state = Arc::new(AppState {
        token,
        hosts,
        results,
        requests,
        live,
    });
    let app = Router::new()
        .route("/", get(index))
        .route("/ws", get(websocket))
        .route("/assets/{name}", get(asset))
        .with_state(state);
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|source| ViewError::Start {
            what: "runtime",
            source,
        })?;
    let (shutdown_tx, shutdown_rx) = oneshot::channel::<()>();
    let server = std::thread::Builder::new()
        .name("view-server".into())
        .spawn(move || {
            runtime.block_on(async move {
                let Ok(listener) = tokio::net::TcpListener::from_std(listener) else {
                    return;
                };
                let _ = axum::serve(listener, app)
                    .with_graceful_shutdown(async {
                        let _ = shutdown_rx.await;
                    })
                    .await;
            });
            // Open WebSockets would keep a graceful shutdown waiting: the runtime's drop
            // cancels them.
        })
        .map_err(|source| ViewError::Start {
            what: "server thread",
            source,
        })?;
    Ok(ViewServer {
        url,
        addr,
        shutdown: Some(shutdown_tx),
        server: Some(server),
        worker: None,
    })
}

/// Refuse a request whose `Host` is not ours (DNS rebinding) or, where asked, that lacks the
/// token (another page in the browser); a WebSocket's `Origin`, when sent, must be ours too.
fn authorize(
    state: &AppState,
    headers: &HeaderMap,
    uri: &Uri,
    token: bool,
) -> Result<(), Response> {
    let host = headers
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .unwrap_or_default();
    if !state.hosts.iter().any(|h| h == host) {
        return Err((
            StatusCode::FORBIDDEN,
            format!(
                "blocksim view answers only requests for {}; this one was for `{host}`",
                state.hosts.join(" or ")
            ),
        )
            .into_response());
    }
    if let Some(origin) = headers.get(header::ORIGIN).and_then(|h| h.to_str().ok()) {
        if !state.hosts.iter().any(|h| origin == format!("http://{h}")) {
            return Err((
                StatusCode::FORBIDDEN,
                format!("blocksim view: requests from the page at `{origin}` are refused"),
            )
                .into_response());
        }
    }
    if token {
        let given = uri
            .query()
            .unwrap_or_default()
            .split('&')
            .find_map(|kv| kv.strip_prefix("token="));
        if given != Some(state.token.as_str()) {
            return Err((
                StatusCode::FORBIDDEN,
                "blocksim view: open the URL the command printed (with its ?token=...)",
            )
                .into_response());
        }
    }
    Ok(())
}

async fn index(State(state): State<Arc<AppState>>, headers: HeaderMap, uri: Uri) -> Response {
    if let Err(refused) = authorize(&state, &headers, &uri, true) {
        return refused;
    }
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        INDEX_HTML,
    )
        .into_response()
}

async fn asset(
    State(state): State<Arc<AppState>>,
    axum::extract::Path(name): axum::extract::Path<String>,
    headers: HeaderMap,
    uri: Uri,
) -> Response {
    if let Err(refused) = authorize(&state, &headers, &uri, false) {
        return refused;
    }
    let (kind, body) = match name.as_str() {
        "view.js" => ("text/javascript; charset=utf-8", VIEW_JS),
        "view.css" => ("text/css; charset=utf-8", VIEW_CSS),
        "uPlot.iife.min.js" => ("text/javascript; charset=utf-8", UPLOT_JS),
        "uPlot.min.css" => ("text/css; charset=utf-8", UPLOT_CSS),
        "uPlot.LICENSE" => ("text/plain; charset=utf-8", UPLOT_LICENSE),
        _ => return (StatusCode::NOT_FOUND, "no such asset").into_response(),
    };
    ([(header::CONTENT_TYPE, kind)], body).into_response()
}

async fn websocket(
    State(state): State<Arc<AppState>>,
    headers: HeaderMap,
    uri: Uri,
    upgrade: WebSocketUpgrade,
) -> Response {
    if let Err(refused) = authorize(&state, &headers, &uri, true) {
        return refused;
    }
    upgrade.on_upgrade(move |socket| session(state, socket))
}

/// Waits for the next live message; never ready without a live run.
async fn next_live(
    rx: &mut Option<broadcast::Receiver<Arc<String>>>,
) -> Result<Arc<String>, broadcast::error::RecvError> {
    match rx {
        Some(rx) => rx.recv().await,
        None => std::future::pending().await,
    }
}

async fn session(state: Arc<AppState>, mut socket: WebSocket) {
    let mut results = state.results.clone();
    // Subscribe before the snapshot: a row recorded in between comes twice, and the page
    // places rows by index, so that is harmless; a row lost would not be.
    let mut live_rx = state.live.as_ref().map(|l| l.tx.subscribe());
    let mut first: Vec<String> = Vec::new();
    let current = results.borrow_and_update().clone();
    if !current.is_empty() {
        first.push(current.as_ref().clone());
    }
    if let Some(live) = &state.live {
        first.extend(live.snapshot());
    }
    for text in first {
        if socket.send(Message::Text(text.into())).await.is_err() {
            return;
        }
    }
    loop {
        tokio::select! {
            changed = results.changed() => {
                if changed.is_err() {
                    // The worker has stopped; the page keeps what it has.
                    results = watch::channel(Arc::new(String::new())).1;
                    continue;
                }
                let text = results.borrow_and_update().clone();
                if socket.send(Message::Text(text.as_str().into())).await.is_err() {
                    return;
                }
            }
            live = next_live(&mut live_rx) => {
                let texts = match live {
                    Ok(text) => vec![text.as_ref().clone()],
                    // Too slow a page: start it again from everything recorded.
                    Err(broadcast::error::RecvError::Lagged(_)) => {
                        state.live.as_ref().map(|l| l.snapshot()).unwrap_or_default()
                    }
                    Err(broadcast::error::RecvError::Closed) => {
                        live_rx = None;
                        continue;
                    }
                };
                for text in texts {
                    if socket.send(Message::Text(text.into())).await.is_err() {
                        return;
                    }
                }
            }
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Text(text))) => handle(&state, text.as_str()),
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => return,
                Some(Ok(_)) => {}
            },
        }
    }
}

/// A message from the page: `{type: set, name, value, request}` or `{type: reset}`.
fn handle(state: &AppState, text: &str) {
    let Some(requests) = &state.requests else {
        return;
    };
    let Ok(message) = serde_json::from_str::<Value>(text) else {
        return;
    };
    match message["type"].as_str() {
        Some("set") => {
            if let (Some(name), Some(value)) = (message["name"].as_str(), message["value"].as_f64())
            {
                requests.set(name, value, message["request"].as_u64());
            }
        }
        Some("reset") => requests.reset(),
        _ => {}
    }
}
