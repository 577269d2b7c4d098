//! `blocksim gallery`: regenerate every figure of the paper into `docs/figures/`.
//!
//! Why a subcommand and not a script: the list of figures and the exact settings of each
//! (which `--set`, which `--family`) live in one reviewed place, run the same code paths as
//! `blocksim run --plot` and `blocksim graph`, and need nothing but the binary. Each entry
//! prints the equivalent command line, so every picture can be reproduced by hand. A diagram
//! that does not exist yet is skipped and listed at the end; any other error fails the run.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::graph::{self, Format};

/// `blocksim gallery` arguments.
#[derive(Args)]
pub struct GalleryArgs {
    /// Where the diagrams are.
    #[arg(long, default_value = "diagrams")]
    pub diagrams: PathBuf,
    /// Where the figures go.
    #[arg(long, default_value = "docs/figures")]
    pub out: PathBuf,
}

/// A response figure: a diagram run (possibly as a family) and plotted.
struct Response {
    /// Output name, without `.svg`.
    name: &'static str,
    diagram: &'static str,
    sets: &'static [&'static str],
    family: Option<&'static str>,
    title: Option<&'static str>,
}

/// The responses of the paper, in figure order.
const RESPONSES: &[Response] = &[
    Response {
        name: "fig02_feedforward_response",
        diagram: "fig01_feedforward.yaml",
        sets: &[],
        family: None,
        title: None,
    },
    Response {
        name: "fig04_rm_dtc_dipdt_no_dead_time",
        diagram: "fig03_rm_dtc_dipdt.yaml",
        sets: &["Td=0", "Tm=0", "Kp=KP", "Kd=KD", "Tfd=0.2"],
        family: Some("Km=0.8,1,1.2"),
        title: Some("Fig. 4: RM-DTC without dead time (21), Km in {0.8, 1, 1.2}"),
    },
    Response {
        name: "fig05_rm_dtc_dipdt",
        diagram: "fig03_rm_dtc_dipdt.yaml",
        sets: &[],
        family: Some("Km=0.8,1,1.2"),
        title: Some("Fig. 5: RM-DTC, Td = Tm = 0.4, Tc = To = 0.8, Km in {0.8, 1, 1.2}"),
    },
    Response {
        name: "fig06_pid_2dof",
        diagram: "fig06_pid_2dof.yaml",
        sets: &[],
        family: Some("Km=0.8,1,1.2"),
        title: None,
    },
    Response {
        name: "fig09_ipdt_saturated",
        diagram: "fig09_ipdt_saturated.yaml",
        sets: &[],
        family: None,
        title: None,
    },
    Response {
        name: "fig11_rm_dtc_ipdt",
        diagram: "fig10_rm_dtc_ipdt.yaml",
        sets: &[],
        family: None,
        title: None,
    },
    Response {
        name: "fig12_rm_dtc_ipdt_to025_n3",
        diagram: "fig10_rm_dtc_ipdt.yaml",
        sets: &["To=0.25", "n=3"],
        family: None,
        title: Some("Fig. 12: IPDT RM-DTC with dynamic saturation, To = 0.25, n = 3"),
    },
    Response {
        name: "fig16_dipdt_integrator_limited",
        diagram: "fig15_dipdt_integrator_limited.yaml",
        sets: &[],
        family: None,
        title: None,
    },
];

/// A frequency-response figure: `blocksim freq` with a Bode and a Nyquist plot.
struct FreqFigure {
    /// Output names of the Bode and the Nyquist plot, without `.svg`.
    bode: &'static str,
    nyquist: Option<&'static str>,
    diagram: &'static str,
    /// `--from NAME --to NAME` or `--loop NAME`.
    from_to: Option<(&'static str, &'static str)>,
    loop_at: Option<&'static str>,
    omega_range: &'static str,
}

/// The frequency responses of the paper's loops.
const FREQS: &[FreqFigure] = &[
    FreqFigure {
        bode: "fig03_bode_di_y",
        nyquist: None,
        diagram: "fig03_rm_dtc_dipdt.yaml",
        from_to: Some(("d_i", "plant.y")),
        loop_at: None,
        omega_range: "2.5e-3:250:2000",
    },
    FreqFigure {
        bode: "fig03_loop_bode",
        nyquist: Some("fig03_loop_nyquist"),
        diagram: "fig03_rm_dtc_dipdt.yaml",
        from_to: None,
        loop_at: Some("ctrl.u_s"),
        omega_range: "1e-2:1e2:2000",
    },
    FreqFigure {
        bode: "fig06_loop_bode",
        nyquist: Some("fig06_loop_nyquist"),
        diagram: "fig06_pid_2dof.yaml",
        from_to: None,
        loop_at: Some("CQ"),
        omega_range: "1e-2:1e2:2000",
    },
];

/// The diagram pictures: (output name without extension, diagram).
const PICTURES: &[(&str, &str)] = &[
    ("fig01_feedforward_diagram", "fig01_feedforward.yaml"),
    ("fig03_rm_dtc_dipdt_diagram", "fig03_rm_dtc_dipdt.yaml"),
    ("fig06_pid_2dof_diagram", "fig06_pid_2dof.yaml"),
    ("fig09_ipdt_saturated_diagram", "fig09_ipdt_saturated.yaml"),
    ("fig10_rm_dtc_ipdt_diagram", "fig10_rm_dtc_ipdt.yaml"),
    (
        "fig15_dipdt_integrator_limited_diagram",
        "fig15_dipdt_integrator_limited.yaml",
    ),
];

/// Run `blocksim gallery`.
pub fn command(args: &GalleryArgs) -> Result<(), String> {
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("{}: cannot create: {e}", args.out.display()))?;
    let mut missing = Vec::new();
    let mut written = 0;
    let mut index = String::from(
        "# Figures\n\nGenerated by `cargo run --release -- gallery` (src/gallery.rs); do not edit by hand.\n\
         Each entry is the equivalent command line.\n\n## Responses\n\n",
    );
    let diagram = |name: &str| -> Option<PathBuf> {
        let p = args.diagrams.join(name);
        p.exists().then_some(p)
    };
    for r in RESPONSES {
        let Some(file) = diagram(r.diagram) else {
            missing.push(format!("{} (needs {})", r.name, r.diagram));
            continue;
        };
        let svg = args.out.join(format!("{}.svg", r.name));
        let sets: Vec<String> = r.sets.iter().map(|s| s.to_string()).collect();
        let line = command_line(&file, &sets, r.family, &svg);
        eprintln!("{line}");
        index.push_str(&format!("- [{0}.svg]({0}.svg): `{line}`\n", r.name));
        // The file's options, checked when it was compiled.
        let configure = |_: &mut blocksim_engine::compile::Model| Ok(());
        crate::plot::run_family(
            &file,
            &sets,
            r.family,
            crate::plot::Targets {
                out: None,
                plot: Some(&svg),
                title: r.title,
            },
            &|sets| crate::load(&file, sets),
            &configure,
            None,
            None,
        )
        .map_err(|e| format!("{}: {e}", r.name))?;
        written += 1;
    }
    index.push_str("\n## Frequency responses\n\n");
    for f in FREQS {
        let Some(file) = diagram(f.diagram) else {
            missing.push(format!("{} (needs {})", f.bode, f.diagram));
            continue;
        };
        let bode = args.out.join(format!("{}.svg", f.bode));
        let nyquist = f.nyquist.map(|n| args.out.join(format!("{n}.svg")));
        let mut line = format!("blocksim freq {}", file.display());
        if let Some((from, to)) = f.from_to {
            line.push_str(&format!(" --from {from} --to {to}"));
        }
        if let Some(l) = f.loop_at {
            line.push_str(&format!(" --loop {l}"));
        }
        line.push_str(&format!(
            " --omega-range {} --plot {}",
            f.omega_range,
            bode.display()
        ));
        if let Some(n) = &nyquist {
            line.push_str(&format!(" --nyquist {}", n.display()));
        }
        eprintln!("{line}");
        let links: Vec<String> = std::iter::once(f.bode)
            .chain(f.nyquist)
            .map(|n| format!("[{n}.svg]({n}.svg)"))
            .collect();
        index.push_str(&format!("- {}: `{line}`\n", links.join(", ")));
        let freq_args = crate::analysis::FreqArgs {
            file: file.clone(),
            from: f.from_to.map(|p| p.0.to_string()),
            to: f.from_to.map(|p| vec![p.1.to_string()]).unwrap_or_default(),
            loop_at: f.loop_at.map(str::to_string),
            omega: Vec::new(),
            omega_range: Some(f.omega_range.to_string()),
            set: Vec::new(),
            at: None,
            out: None,
            plot: Some(bode),
            nyquist,
            step: None,
            json: false,
            quiet: true,
        };
        crate::analysis::freq_command(&freq_args).map_err(|e| format!("{}: {e}", f.bode))?;
        written += 1 + f.nyquist.is_some() as usize;
    }
    for (name, d) in PICTURES {
        let Some(file) = diagram(d) else {
            missing.push(format!("{name} (needs {d})"));
            continue;
        };
        let model = crate::load(&file, &[])?;
        if !index.contains("## Diagrams") {
            index.push_str("\n## Diagrams\n\n");
        }
        index.push_str(&format!(
            "- [{0}.svg]({0}.svg), [{0}.dot]({0}.dot): `blocksim graph {1} --out {2}` (and `--format dot`)\n",
            name,
            file.display(),
            args.out.join(format!("{name}.svg")).display()
        ));
        for (format, ext) in [(Format::Svg, "svg"), (Format::Dot, "dot")] {
            let out = args.out.join(format!("{name}.{ext}"));
            eprintln!("blocksim graph {} --out {}", file.display(), out.display());
            graph::write_text(&out, &graph::render(&model, format))?;
            written += 1;
        }
    }
    if !missing.is_empty() {
        eprintln!("missing diagrams, skipped: {}", missing.join(", "));
        index.push_str(&format!(
            "\nMissing (diagram not there yet): {}\n",
            missing.join(", ")
        ));
    }
    graph::write_text(&args.out.join("README.md"), &index)?;
    eprintln!("{} files written to {}", written + 1, args.out.display());
    Ok(())
}

/// The `blocksim run` command line that makes the same figure.
fn command_line(file: &Path, sets: &[String], family: Option<&str>, svg: &Path) -> String {
    let mut line = format!("blocksim run {}", file.display());
    for s in sets {
        line.push_str(&format!(" --set {s}"));
    }
    if let Some(f) = family {
        line.push_str(&format!(" --family {f}"));
    }
    line.push_str(&format!(" --plot {}", svg.display()));
    line
}
