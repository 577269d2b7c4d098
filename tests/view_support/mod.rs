//! Helpers of the browser tests (tests/view_browser.rs): headless Chromium driven over the
//! DevTools protocol (JSON over a WebSocket: tungstenite, which axum already brings), and
//! `blocksim view` as a process. Everything started here is stopped on drop, also when a test
//! fails.

#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::{json, Value};

/// Where Chromium is: `BLOCKSIM_CHROMIUM`, else `chromium` or `chromium-browser` on the PATH.
pub fn chromium_path() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("BLOCKSIM_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser"] {
            let candidate = dir.join(name);
            if candidate.is_file() {
                return Some(candidate);
            }
        }
    }
    None
}

/// Chromium, or `None` with a loud message when it is not installed. In CI (`CI=true`) a
/// missing browser fails the test: .ci/run installs it.
pub fn chromium_or_skip(test: &str) -> Option<PathBuf> {
    match chromium_path() {
        Some(p) => Some(p),
        None if std::env::var("CI").is_ok_and(|v| v == "true") => {
            panic!("{test}: chromium is not installed, and CI=true: .ci/run must install it (apt-get install chromium)")
        }
        None => {
            eprintln!("\n*** SKIPPED {test}: chromium is not installed (apt-get install chromium); the page is NOT tested ***\n");
            None
        }
    }
}

/// Headless Chromium with a fresh profile, and a DevTools connection to its page. Dropping it
/// ends the browser (SIGTERM, then SIGKILL) and removes the profile.
pub struct Browser {
    child: Child,
    profile: PathBuf,
    socket: tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>,
    next_id: u64,
}

impl Browser {
    pub fn start(chromium: &Path, width: u32, height: u32) -> Browser {
        let profile = std::env::temp_dir().join(format!(
            "blocksim-view-chromium-{}-{}",
            std::process::id(),
            rand_bits()
        ));
        std::fs::create_dir_all(&profile).unwrap();
        let mut child = Command::new(chromium)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--remote-debugging-port=0",
                "--remote-debugging-address=127.0.0.1",
                &format!("--window-size={width},{height}"),
                &format!("--user-data-dir={}", profile.display()),
                "about:blank",
            ])
            // Chromium puts its singleton socket in `$TMPDIR/org.chromium.Chromium.*`, outside
            // the profile: inside it, the directory goes when the profile does.
            .env("TMPDIR", &profile)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {}: {e}", chromium.display()));
        // "DevTools listening on ws://127.0.0.1:PORT/devtools/browser/..." on stderr; the rest
        // of stderr is drained so the browser never blocks on it.
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(rest) = line.split("DevTools listening on ").nth(1) {
                    let _ = tx.send(rest.trim().to_string());
                }
            }
        });
        let mut browser_guard = KillOnDrop(Some(child), profile.clone());
        let endpoint = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("chromium printed no DevTools endpoint within 30 s");
        let port: u16 = endpoint
            .trim_start_matches("ws://127.0.0.1:")
            .split('/')
            .next()
            .and_then(|p| p.parse().ok())
            .unwrap_or_else(|| panic!("unexpected DevTools endpoint {endpoint}"));
        let page = page_target(port);
        let (socket, _) = tungstenite::connect(page.as_str())
            .unwrap_or_else(|e| panic!("connecting to the page's DevTools at {page}: {e}"));
        if let tungstenite::stream::MaybeTlsStream::Plain(s) = socket.get_ref() {
            s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
        }
        let child = browser_guard.0.take().unwrap();
        let mut browser = Browser {
            child,
            profile,
            socket,
            next_id: 0,
        };
        browser.call("Page.enable", json!({}));
        browser.call("Runtime.enable", json!({}));
        browser
    }

    /// One DevTools command and its result (events in between are skipped).
    pub fn call(&mut self, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = self.next_id;
        let text = json!({"id": id, "method": method, "params": params}).to_string();
        self.socket
            .send(tungstenite::Message::Text(text.into()))
            .unwrap_or_else(|e| panic!("DevTools {method}: {e}"));
        loop {
            let message = self
                .socket
                .read()
                .unwrap_or_else(|e| panic!("DevTools {method}: {e}"));
            let tungstenite::Message::Text(text) = message else {
                continue;
            };
            let value: Value = serde_json::from_str(text.as_str()).unwrap();
            if value["id"].as_u64() == Some(id) {
                if let Some(error) = value.get("error") {
                    panic!("DevTools {method}: {error}");
                }
                return value["result"].clone();
            }
        }
    }

    /// Evaluate JavaScript in the page (promises awaited) and return its value.
    pub fn eval(&mut self, expression: &str) -> Value {
        let r = self.call(
            "Runtime.evaluate",
            json!({"expression": expression, "returnByValue": true, "awaitPromise": true}),
        );
        if let Some(e) = r.get("exceptionDetails") {
            panic!("page script `{expression}` threw: {e}");
        }
        r["result"]["value"].clone()
    }

    /// Poll `expression` until it is true; panic with `what` after `limit`.
    pub fn wait_for(&mut self, expression: &str, limit: Duration, what: &str) {
        let deadline = Instant::now() + limit;
        loop {
            if self.eval(expression) == Value::Bool(true) {
                return;
            }
            if Instant::now() > deadline {
                let error = self.eval("String(window.blocksimView && window.blocksimView.error)");
                panic!("waited {limit:?} for {what} (`{expression}`); the page's error: {error}");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    pub fn navigate(&mut self, url: &str) {
        self.call("Page.navigate", json!({"url": url}));
    }

    /// A mouse press at `(x0, y)`, moves in `steps` to `(x1, y)`, release: a slider dragged.
    pub fn drag(&mut self, x0: f64, x1: f64, y: f64, steps: usize) {
        let mouse = |kind: &str, x: f64, buttons: u32| json!({"type": kind, "x": x, "y": y, "button": "left", "buttons": buttons, "clickCount": 1});
        self.call("Input.dispatchMouseEvent", mouse("mousePressed", x0, 1));
        for k in 1..=steps {
            let x = x0 + (x1 - x0) * k as f64 / steps as f64;
            self.call("Input.dispatchMouseEvent", mouse("mouseMoved", x, 1));
        }
        self.call("Input.dispatchMouseEvent", mouse("mouseReleased", x1, 0));
    }

    /// A PNG of the whole page.
    pub fn screenshot(&mut self) -> Vec<u8> {
        let r = self.call(
            "Page.captureScreenshot",
            json!({"format": "png", "captureBeyondViewport": true}),
        );
        base64_decode(r["data"].as_str().expect("screenshot data"))
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.socket.close(None);
        stop_child(&mut self.child);
        let _ = std::fs::remove_dir_all(&self.profile);
    }
}

/// Holds the browser until the DevTools connection is up (a failure there still ends it).
struct KillOnDrop(Option<Child>, PathBuf);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        if let Some(child) = self.0.as_mut() {
            stop_child(child);
            let _ = std::fs::remove_dir_all(&self.1);
        }
    }
}

/// SIGTERM (Chromium then ends its own helper processes), SIGKILL after 5 s; reaped.
pub fn stop_child(child: &mut Child) {
    if let Ok(None) = child.try_wait() {
        unsafe {
            libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
        }
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = child.kill();
    }
    let _ = child.wait();
}

fn rand_bits() -> u128 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u8(0);
    h.finish() as u128
}

/// The DevTools WebSocket of the browser's first page (GET /json/list).
fn page_target(port: u16) -> String {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        if let Ok(mut s) = TcpStream::connect(("127.0.0.1", port)) {
            // The DevTools server keeps the connection open (and ignores HTTP/1.0): read the
            // headers, then Content-Length bytes.
            let _ = s.set_read_timeout(Some(Duration::from_secs(5)));
            let _ = write!(
                s,
                "GET /json/list HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n"
            );
            let mut bytes = Vec::new();
            let mut chunk = [0u8; 4096];
            let text = loop {
                let text = String::from_utf8_lossy(&bytes).into_owned();
                if let Some(end) = text.find("\r\n\r\n") {
                    let length = text[..end]
                        .lines()
                        .find_map(|l| {
                            l.to_ascii_lowercase()
                                .strip_prefix("content-length:")
                                .map(|v| v.trim().parse::<usize>().unwrap_or(0))
                        })
                        .unwrap_or(0);
                    if bytes.len() >= end + 4 + length {
                        break text;
                    }
                }
                match s.read(&mut chunk) {
                    Ok(0) | Err(_) => break text,
                    Ok(n) => bytes.extend_from_slice(&chunk[..n]),
                }
            };
            if let Some(start) = text.find('[') {
                if let Ok(Value::Array(targets)) = serde_json::from_str::<Value>(&text[start..]) {
                    if let Some(url) = targets
                        .iter()
                        .find(|t| t["type"] == "page")
                        .and_then(|t| t["webSocketDebuggerUrl"].as_str())
                    {
                        return url.to_string();
                    }
                }
            }
        }
        assert!(
            Instant::now() < deadline,
            "chromium's DevTools listed no page within 20 s"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn base64_decode(text: &str) -> Vec<u8> {
    let value = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => (c - b'A') as u32,
            b'a'..=b'z' => (c - b'a' + 26) as u32,
            b'0'..=b'9' => (c - b'0' + 52) as u32,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {c}"),
        }
    };
    let bytes: Vec<u8> = text.bytes().filter(|&c| c != b'=' && c != b'\n').collect();
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for chunk in bytes.chunks(4) {
        let mut n = 0u32;
        for (i, &c) in chunk.iter().enumerate() {
            n |= value(c) << (18 - 6 * i);
        }
        out.push((n >> 16) as u8);
        if chunk.len() > 2 {
            out.push((n >> 8) as u8);
        }
        if chunk.len() > 3 {
            out.push(n as u8);
        }
    }
    out
}

/// A `blocksim` process whose stdout and stderr lines are collected; killed on drop.
pub struct Blocksim {
    child: Child,
    lines: mpsc::Receiver<String>,
    pub seen: Vec<String>,
}

impl Blocksim {
    pub fn spawn(args: &[&str], cwd: &Path) -> Blocksim {
        let mut child = Command::new(env!("CARGO_BIN_EXE_blocksim"))
            .args(args)
            .current_dir(cwd)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("starting blocksim: {e}"));
        let (tx, lines) = mpsc::channel();
        for stream in [
            Box::new(child.stdout.take().unwrap()) as Box<dyn Read + Send>,
            Box::new(child.stderr.take().unwrap()),
        ] {
            let tx = tx.clone();
            std::thread::spawn(move || {
                for line in BufReader::new(stream).lines().map_while(Result::ok) {
                    let _ = tx.send(line);
                }
            });
        }
        Blocksim {
            child,
            lines,
            seen: Vec::new(),
        }
    }

    /// The page's URL from the `blocksim view: open URL` line.
    pub fn url(&mut self) -> String {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if let Some(rest) = line.strip_prefix("blocksim view: open ") {
                        return rest.split_whitespace().next().unwrap().to_string();
                    }
                }
                Err(_) => panic!(
                    "blocksim printed no URL within 30 s; its output:\n{}",
                    self.seen.join("\n")
                ),
            }
        }
    }

    /// SIGINT, as Ctrl-C; the exit status within 10 s.
    pub fn interrupt(&mut self) -> std::process::ExitStatus {
        unsafe {
            libc::kill(self.child.id() as libc::pid_t, libc::SIGINT);
        }
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            assert!(
                Instant::now() < deadline,
                "blocksim did not end within 10 s of SIGINT"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Blocksim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A directory removed on drop: the tests' one kind (tests/scratch).
#[path = "../scratch/mod.rs"]
mod scratch;
pub use scratch::Scratch;

/// Red pixels (the second signal of a panel, `#d62728`) in the first panel's canvas: the curve
/// is drawn, not only the frame.
pub const RED_PIXELS: &str = "(() => { const c = document.querySelector('#panels canvas'); \
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; let n = 0; \
  for (let i = 0; i < d.length; i += 4) if (d[i] > 150 && d[i+1] < 110 && d[i+2] < 110 && d[i+3] > 200) n++; \
  return n; })()";

/// Pixels of any curve colour (saturated: the channels differ by more than 80) in the first
/// panel's canvas; the grid and the axes are grey.
pub const CURVE_PIXELS: &str = "(() => { const c = document.querySelector('#panels canvas'); \
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; let n = 0; \
  for (let i = 0; i < d.length; i += 4) { const hi = Math.max(d[i], d[i+1], d[i+2]), lo = Math.min(d[i], d[i+1], d[i+2]); \
  if (d[i+3] > 200 && hi - lo > 80) n++; } return n; })()";

/// Resolves after the page's next animation frame (a queued redraw has run).
pub const NEXT_FRAME: &str = "new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(() => resolve(true))))";
