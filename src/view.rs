//! `blocksim view FILE` and the page of `run --view` (docs/view.md): the CLI's half, which
//! parses the options, draws the diagram picture for the page and waits for Ctrl-C. The server,
//! the page and the re-run worker are the `blocksim-view` crate.

use std::net::IpAddr;
use std::path::PathBuf;
use std::sync::Arc;

use clap::Args;

use crate::graph;

/// `blocksim view` arguments.
#[derive(Args)]
pub struct ViewArgs {
    /// The diagram file.
    pub file: PathBuf,
    /// The port to serve the page on (0: any free one).
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// Open the page in the desktop's browser (xdg-open).
    #[arg(long)]
    pub open: bool,
    /// Listen on this address instead of 127.0.0.1 (e.g. 0.0.0.0 to reach the page from
    /// another machine: anyone who can reach the port and has the URL's token can then drive it).
    #[arg(long, value_name = "ADDR")]
    pub bind: Option<IpAddr>,
    /// Overlay one run per value of a parameter (the others as the sliders set them).
    #[arg(long, value_name = "NAME=v1,v2,...")]
    pub family: Option<String>,
    /// Bode plot from this input point (with --to), at the initial operating point.
    #[arg(long, requires = "to")]
    pub from: Option<String>,
    /// Bode plot to this signal (with --from).
    #[arg(long, requires = "from")]
    pub to: Option<String>,
    /// Open the loop at this signal: its Bode plot, margins, Ms and Mt (as `freq --loop`).
    #[arg(long = "loop", value_name = "SIGNAL")]
    pub loop_at: Option<String>,
    /// The frequency grid LO:HI:N (rad/s, log-spaced).
    #[arg(
        long = "omega-range",
        value_name = "LO:HI:N",
        default_value = "1e-3:1e2:300"
    )]
    pub omega_range: String,
}

/// The page's diagram picture.
fn graph_fn() -> blocksim_view::GraphFn {
    Arc::new(|model| graph::render(model, graph::Format::Svg))
}

/// Run `blocksim view`: serve until Ctrl-C.
pub fn command(args: &ViewArgs) -> Result<(), String> {
    if !args.file.is_file() {
        return Err(format!(
            "{}: no such diagram file (blocksim view FILE.yaml)",
            args.file.display()
        ));
    }
    let family = match &args.family {
        None => None,
        Some(text) => {
            let family = crate::plot::Family::parse(text)?;
            let values = family
                .values
                .iter()
                .map(|v| {
                    v.parse::<f64>().map_err(|_| {
                        format!(
                            "--family {text}: `{v}` is not a number (view families take numbers)"
                        )
                    })
                })
                .collect::<Result<Vec<f64>, String>>()?;
            Some((family.name, values))
        }
    };
    let options = blocksim_view::ViewOptions {
        bind: args
            .bind
            .unwrap_or(IpAddr::V4(std::net::Ipv4Addr::LOCALHOST)),
        port: args.port,
        family,
        bode: args.from.clone().zip(args.to.clone()),
        loop_at: args.loop_at.clone(),
        omegas: crate::analysis::omegas(&[], Some(&args.omega_range))?,
    };
    blocksim_hw::install_stop_signal_handler().map_err(|e| e.to_string())?;
    let server = blocksim_view::view(
        args.file.clone(),
        crate::registry(),
        blocksim::diagram_source(),
        graph_fn(),
        options,
    )
    .map_err(|e| e.to_string())?;
    // The URL on stdout too: a script (or a test) reads it there.
    crate::stdout::write_all(format!("{}\n", server.url()).as_bytes())?;
    announce(&server, args.open);
    wait_for_stop();
    drop(server);
    Ok(())
}

/// Tell the user the URL (stderr: a live run's stdout may be its CSV) and open it if asked.
pub fn announce(server: &blocksim_view::ViewServer, open: bool) {
    blocksim_hw::console::line(&format!(
        "blocksim view: open {} (Ctrl-C to stop)",
        server.url()
    ));
    if open {
        let url = server.url().to_string();
        // Waited for on a thread of its own, so no zombie is left and Ctrl-C is not held up.
        std::thread::spawn(move || {
            match std::process::Command::new("xdg-open")
                .arg(&url)
                .stdin(std::process::Stdio::null())
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
            {
                Ok(mut child) => {
                    let _ = child.wait();
                }
                Err(e) => {
                    blocksim_hw::console::line(&format!(
                        "note: --open: cannot run xdg-open ({e}); open the URL above yourself"
                    ));
                }
            }
        });
    }
}

/// Until SIGINT, SIGTERM, SIGHUP or SIGQUIT.
pub fn wait_for_stop() {
    while !blocksim_hw::stop_requested() {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// The page of a live run (`run --view`): serves the scopes of `plot`; the run records into
/// the returned feed.
pub fn live(
    title: String,
    plot: Option<blocksim_engine::load::spec::PlotSpec>,
) -> Result<(blocksim_view::ViewServer, blocksim_view::LiveFeed), String> {
    let (server, feed) = blocksim_view::live(title, plot, blocksim_view::ViewOptions::default())
        .map_err(|e| e.to_string())?;
    announce(&server, false);
    Ok((server, feed))
}
