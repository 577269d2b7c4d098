//! The engine as a library (issue 14, items 1-3): diagrams from strings and memory, subsystem
//! files through a search path, and a `Simulation` a host owns (re-run, reset, parameters).

use std::path::Path;
use std::process::Command;

use blocksim_engine::{MemorySource, Simulation};

mod scratch;
use scratch::Scratch;

/// A loop with noise: uniform noise (a new draw every 0.1 s) plus gaussian noise (every
/// 0.15 s; its draws come in pairs, so a half-used pair must not leak into the next run) into
/// a first-order lag x' = n + g - x, sampled by a hold. Two runs of one Simulation give the
/// same bits.
const NOISY: &str = "simulation: {stop: 5, output_step: 0.05}\nblocks:\n  \
    n: {type: uniform_noise, seed: 7, sample_time: 0.1}\n  \
    g: {type: gaussian_noise, seed: 3, sample_time: 0.15}\n  \
    e: {type: sum, signs: \"++-\", in: [n, g, x]}\n  \
    x: {type: integrator, in: [e]}\n  \
    z: {type: zero_order_hold, sample_time: 0.25, in: [x]}\n\
    record: [n, x, z]\n";

fn bits(sim: &Simulation) -> Vec<Vec<u64>> {
    let rec = sim.recording();
    let mut out = vec![rec.t.iter().map(|v| v.to_bits()).collect::<Vec<_>>()];
    out.extend(
        rec.columns
            .iter()
            .map(|c| c.iter().map(|v| v.to_bits()).collect()),
    );
    out
}

#[test]
fn two_runs_of_a_noisy_diagram_are_bit_identical() {
    let registry = blocksim::registry();
    let mut sim = Simulation::from_str(NOISY, &registry).unwrap();
    sim.run().unwrap();
    let first = bits(&sim);
    // 101 rows on the 0.05 grid over [0, 5]; the noise takes 51 draws, not one repeated value.
    assert_eq!(first[0].len(), 101);
    let mut draws = sim.column("n").unwrap().to_vec();
    draws.sort_by(f64::total_cmp);
    draws.dedup();
    assert!(draws.len() > 40, "{} distinct noise values", draws.len());
    sim.run().unwrap();
    assert_eq!(bits(&sim), first, "second run differs");
    sim.reset();
    assert!(sim.recording().t.is_empty());
    sim.run().unwrap();
    assert_eq!(bits(&sim), first, "run after reset differs");
    // And a model compiled afresh (blocks as built) gives the same bits as the re-runs.
    let mut fresh = Simulation::from_str(NOISY, &registry).unwrap();
    fresh.run().unwrap();
    assert_eq!(bits(&fresh), first);
}

/// y = integral of K from 0 with a dead time D in front: y(t) = K (t - D) for t >= D, exact
/// for dopri5 (a linear polynomial), so to rounding.
const GAIN: &str = "params: {K: 2, D: 0.5}\nsimulation: {stop: 4, output_step: 0.5}\nblocks:\n  \
    c: {type: constant, value: K}\n  \
    d: {type: transport_delay, delay: D, in: [c]}\n  \
    y: {type: integrator, in: [d]}\nrecord: [y]\n";

#[test]
fn a_parameter_change_reruns_without_compiling_when_the_structure_is_the_same() {
    let mut sim = Simulation::from_str(GAIN, &blocksim::registry()).unwrap();
    sim.run().unwrap();
    // y(4) = 2 (4 - 0.5) = 7.
    assert!((sim.value("y").unwrap() - 7.0).abs() < 1e-12);
    sim.set_parameter("K", 3.0).unwrap();
    assert_eq!(sim.recompiles(), 0, "a gain does not change the structure");
    sim.run().unwrap();
    // y(4) = 3 (4 - 0.5) = 10.5; y(2) = 3 (2 - 0.5) = 4.5.
    assert!((sim.value("y").unwrap() - 10.5).abs() < 1e-12);
    assert!((sim.recording().at("y", 2.0).unwrap() - 4.5).abs() < 1e-12);
    // A delay is part of what compile derives (steps, images): compiled again.
    sim.set_parameter("D", 1.0).unwrap();
    assert_eq!(sim.recompiles(), 1);
    sim.run().unwrap();
    // y(4) = 3 (4 - 1) = 9.
    assert!((sim.value("y").unwrap() - 9.0).abs() < 1e-12);
    // run_until: y(2) = 3 (2 - 1) = 3, the last row at t = 2.
    sim.run_until(2.0).unwrap();
    assert_eq!(sim.recording().t.last(), Some(&2.0));
    assert!((sim.value("y").unwrap() - 3.0).abs() < 1e-12);
    // A parameter the file does not have is an error naming it; the simulation is unchanged.
    let e = sim.set_parameter("Q", 1.0).unwrap_err().to_string();
    assert!(e.contains("Q"), "{e}");
    sim.run().unwrap();
    assert!((sim.value("y").unwrap() - 9.0).abs() < 1e-12);
}

/// Subsystem files from memory, relative to the including file; a missing one is named with
/// the file and line of the `file:` that asks for it.
#[test]
fn subsystems_resolve_in_a_memory_source() {
    let top = "simulation: {stop: 1, output_step: 0.5}\nblocks:\n  \
        c: {type: constant, value: 2}\n  \
        g:\n    type: subsystem\n    file: lib/double.yaml\n    in: {u: c}\nrecord: [g]\n";
    let double = "blocks:\n  u: {type: inport}\n  k: {type: gain, gain: 2, in: [u]}\n  \
        y: {type: outport, in: [k]}\n";
    let source = MemorySource::new()
        .with("top.yaml", top)
        .with("lib/double.yaml", double);
    let mut sim = Simulation::from_source(source, "top.yaml", &blocksim::registry()).unwrap();
    sim.run().unwrap();
    assert_eq!(sim.column("g"), Some(&[4.0, 4.0, 4.0][..]));

    let missing = MemorySource::new().with("top.yaml", top);
    let e = Simulation::from_source(missing, "top.yaml", &blocksim::registry())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("top.yaml:6: block `g`, parameter `file`")
            && e.contains("subsystem file lib/double.yaml does not exist"),
        "{e}"
    );
}

/// The CLI finds a subsystem file not next to the diagram in a `--lib-path` directory, or in
/// one of BLOCKSIM_PATH's; without either, the error names the file it looked for.
#[test]
fn the_cli_searches_lib_path_then_blocksim_path() {
    let dir = Scratch::new("libpath");
    let (work, lib) = (dir.join("work"), dir.join("shared"));
    std::fs::create_dir_all(&work).unwrap();
    std::fs::create_dir_all(lib.join("lib")).unwrap();
    std::fs::write(
        work.join("top.yaml"),
        "blocks:\n  c: {type: constant, value: 2}\n  \
         g: {type: subsystem, file: lib/double.yaml, in: {u: c}}\nrecord: [g]\n",
    )
    .unwrap();
    std::fs::write(
        lib.join("lib/double.yaml"),
        "blocks:\n  u: {type: inport}\n  y: {type: outport, in: [u]}\n",
    )
    .unwrap();
    let check = |args: &[&std::ffi::OsStr], env: Option<&Path>| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_blocksim"));
        cmd.arg("check").arg(work.join("top.yaml")).args(args);
        cmd.env_remove("BLOCKSIM_PATH");
        if let Some(p) = env {
            cmd.env(
                "BLOCKSIM_PATH",
                std::env::join_paths([dir.join("nowhere"), p.to_path_buf()]).unwrap(),
            );
        }
        let out = cmd.output().unwrap();
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let (ok, err) = check(&[], None);
    assert!(
        !ok && err.contains("subsystem file") && err.contains("does not exist"),
        "{err}"
    );
    let (ok, err) = check(&["--lib-path".as_ref(), lib.as_os_str()], None);
    assert!(ok, "{err}");
    let (ok, err) = check(&[], Some(&lib));
    assert!(ok, "{err}");
}

/// Issue 14: `Niy(n, To, Td)` (N_iy of the paper's eq. (64)) is a polynomial-valued function
/// the paper crate registers, not the engine's. With `blocksim::registry()` the Fig. 10
/// reference model `F_i = Km s N_iy/(1 + To s)^(n-1)` compiles; for n = 2,
/// N_iy = To^2 + 2 To Td + Td^2/2 (64), so F_i = (Km N_iy/To) s/(s + 1/To) and its unit step
/// response is (Km N_iy/To) e^(-t/To). A registry without the paper crate gives the standard
/// located "unknown function" error (no near match among the math functions).
#[test]
fn niy_comes_from_the_registry_the_host_fills() {
    let yaml = "params: {n: 2, To: 0.25, Td: 0.3, Km: 0.01}\n\
        simulation: {stop: 1, rtol: 1e-10, atol: 1e-14}\n\
        blocks:\n  \
        w: {type: step, time: 0}\n  \
        fi: {type: transfer_fcn, tf: \"Km*s*Niy(n, To, Td)/(1 + To*s)^(n-1)\", in: [w]}\n\
        record: [fi]\n";
    let mut sim = Simulation::from_str(yaml, &blocksim::registry()).unwrap();
    sim.run().unwrap();
    let (to, td, km) = (0.25f64, 0.3f64, 0.01f64);
    let niy2 = to * to + 2.0 * to * td + td * td / 2.0;
    let exact = km * niy2 / to * (-1.0 / to).exp();
    let got = sim.value("fi").unwrap();
    // rtol 1e-10 over 4 time constants: 1e-8 relative is the solver's error, not a model's.
    assert!((got - exact).abs() <= 1e-8 * exact, "{got} vs {exact}");

    let mut without = blocksim_engine::Registry::new();
    blocksim_blocks::register_standard(&mut without);
    let e = Simulation::from_str(yaml, &without)
        .err()
        .expect("Niy is not registered");
    assert_eq!(
        e.to_string(),
        "diagram.yaml:5: block `fi`, parameter `tf`: unknown function 'Niy' in \
         \"Km*s*Niy(n, To, Td)/(1 + To*s)^(n-1)\" at column 6"
    );
}
