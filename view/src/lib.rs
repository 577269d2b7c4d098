//! blocksim-view: `blocksim view FILE` and `blocksim run --view`, a diagram seen live in a browser.
//!
//! Why a crate of its own: it brings an HTTP stack (axum on a single-threaded tokio runtime), a
//! file watcher (notify) and the page's assets (uPlot, vendored under its MIT licence, so the
//! page works offline). The CLI can be built without any of it (its `view` feature), and the
//! engine knows nothing of it.
//!
//! Two ways in:
//! - [`view`]: a worker thread owns a [`Simulation`](blocksim_engine::Simulation) and runs it
//!   again on every slider move and every save of the diagram's files (latest request wins);
//!   each result goes to the page over a WebSocket as JSON: the `plot:` panels' signals at
//!   every recorded row, the solver's counters, the sliders' parameters, and the Bode plot and
//!   loop measures when asked for. A file that does not compile is shown as its error and the
//!   last good plots stay.
//! - [`live`]: a run paced by the caller (`run --realtime --view`) records into a [`LiveFeed`],
//!   which streams the rows to the same scopes as they arrive.
//!
//! The server listens on 127.0.0.1 unless told otherwise, answers only requests whose `Host`
//! header names the address it listens on (a DNS-rebinding page cannot reach it) and serves the
//! page and its WebSocket only with the random token of the URL it prints (another page in the
//! same browser cannot drive it).

#![deny(missing_docs)]

mod error;
mod live;
mod server;
mod worker;

use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;
use std::sync::Arc;

use blocksim_engine::{FileSystem, Model, Registry};

pub use error::ViewError;
pub use live::LiveFeed;
pub use server::ViewServer;

/// Draws the diagram picture (SVG text) of a compiled model; the CLI passes its `graph`.
pub type GraphFn = Arc<dyn Fn(&Model) -> String + Send + Sync>;

/// What the page shows besides the run, and where it is served.
#[derive(Clone, Debug)]
pub struct ViewOptions {
    /// The address to listen on (127.0.0.1 unless the user says otherwise).
    pub bind: IpAddr,
    /// The port; 0 for any free one.
    pub port: u16,
    /// `--family NAME=v1,v2,...`: overlays, one run per value.
    pub family: Option<(String, Vec<f64>)>,
    /// `--from`/`--to`: the Bode plot of this pair.
    pub bode: Option<(String, String)>,
    /// `--loop SIGNAL`: the loop opened there, its margins and peaks.
    pub loop_at: Option<String>,
    /// The frequency grid (rad/s) of the Bode plot and the loop measures.
    pub omegas: Vec<f64>,
}

impl Default for ViewOptions {
    fn default() -> ViewOptions {
        ViewOptions {
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            port: 0,
            family: None,
            bode: None,
            loop_at: None,
            omegas: blocksim_engine::linear::freq::log_space(1e-3, 1e2, 300).unwrap_or_default(),
        }
    }
}

/// Serve the live view of `file`: compile it (with the block types of `registry`, the files of
/// `source`), run it, and run it again on every change until the returned server is dropped.
/// The first run's errors show on the page, not here: a broken file can be fixed while viewed.
pub fn view(
    file: PathBuf,
    registry: Registry,
    source: FileSystem,
    graph: GraphFn,
    options: ViewOptions,
) -> Result<ViewServer, ViewError> {
    server::start_view(file, registry, source, graph, options)
}

/// Serve the scopes of a run the caller makes: the panels of `plot` (every recorded signal
/// without one) fill with the rows recorded into the returned [`LiveFeed`] as they arrive.
pub fn live(
    title: String,
    plot: Option<blocksim_engine::load::spec::PlotSpec>,
    options: ViewOptions,
) -> Result<(ViewServer, LiveFeed), ViewError> {
    server::start_live(title, plot, options)
}
