//! The compiled `Model` as a host sees it (issue #14): read-only accessors over its blocks,
//! signals, delays and sample times; options that change only through the checks the file's
//! own options went through; option errors located at the option's line, whether the file is
//! compiled or its blocks are replaced by `Simulation::set_parameter`.
//!
//! Every expected value is read off the diagram text of the test (its lines, its wiring, its
//! parameters) or is the documented wording of `SimOptions::validate`, the same wording the
//! bad-diagram catalogue checks through the CLI.

use blocksim_engine::block::TransportDelay;
use blocksim_engine::compile::options::{OptionOverrides, OverrideError, SolverKind};
use blocksim_engine::compile::{compile_str, KnownBreakpoint, Model};
use blocksim_engine::run::record::MemoryRecorder;
use blocksim_engine::run::sim::simulate;
use blocksim_engine::{SampleTime, Simulation};

/// Line numbers are 1-based: `name:` is line 1, block `u` line 5, block `x` line 9.
const DIAGRAM: &str = "name: front door\n\
params: {K: 2}\n\
simulation: {stop: 10}\n\
blocks:\n  \
u: {type: step, time: 1}\n  \
s2: {type: step, time: 3}\n  \
g: {type: gain, gain: K, in: [u]}\n  \
d: {type: transport_delay, delay: 0.5, in: [g]}\n  \
x: {type: integrator, initial: 0.5, in: [d]}\n  \
z: {type: zero_order_hold, sample_time: 0.25, in: [s2]}\n\
record: [x, z]\n";

fn model() -> Model {
    compile_str(DIAGRAM, &[], &blocksim::registry()).unwrap()
}

fn index(model: &Model, path: &str) -> usize {
    model
        .block_named(path)
        .unwrap_or_else(|| panic!("no block `{path}`"))
}

#[test]
fn the_accessors_describe_the_diagram_as_written() {
    let model = model();
    assert_eq!(model.name(), "front door");
    assert_eq!(model.file(), std::path::Path::new("diagram.yaml"));
    assert_eq!(model.parameters().collect::<Vec<_>>(), [("K", 2.0)]);
    assert_eq!(model.recorded().collect::<Vec<_>>(), ["x", "z"]);
    assert!(model.plot().is_none());
    assert_eq!(model.num_blocks(), 6);

    let (u, s2, g, d, x, z) = (
        index(&model, "u"),
        index(&model, "s2"),
        index(&model, "g"),
        index(&model, "d"),
        index(&model, "x"),
        index(&model, "z"),
    );
    assert_eq!(model.block(x).kind(), "integrator");
    assert_eq!(model.block(x).ports().states, 1);
    assert_eq!(model.block(x).at().line, Some(9));
    assert_eq!(model.block(u).at().line, Some(5));

    // g reads u; x reads d: one input each, and each signal is its block's output 0.
    let signal_u = model.signal("u").unwrap();
    assert_eq!(model.inputs(g), [signal_u]);
    assert_eq!(model.signal_source(signal_u), (u, 0));
    assert_eq!(model.inputs(x), [model.signal("d").unwrap()]);
    assert_eq!(model.signal_name(model.inputs(z)[0]), "s2");

    // The execution order: every block once, g after the u it reads directly.
    let order = model.execution_order();
    assert_eq!(order.len(), 6);
    let at = |b: usize| order.iter().position(|&o| o == b).unwrap();
    assert!(at(u) < at(g));

    assert_eq!(
        model.transport_delays().collect::<Vec<_>>(),
        [(
            d,
            TransportDelay {
                delay: 0.5,
                initial: 0.0
            }
        )]
    );
    assert_eq!(
        model.sample_times(),
        [(
            z,
            SampleTime {
                period: 0.25,
                offset: 0.0
            }
        )]
    );
    assert_eq!(model.sample_hit_order().collect::<Vec<_>>(), [z]);

    // The integrator is the only state; it starts at its `initial`.
    assert_eq!(model.num_states(), 1);
    assert_eq!(model.states_of(x), 0..1);
    assert!(model.states_of(g).is_empty());
    assert_eq!(model.initial_state(), [0.5]);

    // u's jump at 1 reaches d through g (feedthrough), so its image is at 1 + 0.5; s2's jump
    // at 3 reaches no delay (only the hold).
    assert_eq!(
        model.known_breakpoints(8),
        [
            KnownBreakpoint {
                block: u,
                t: 1.0,
                images: vec![(1.5, d)]
            },
            KnownBreakpoint {
                block: s2,
                t: 3.0,
                images: Vec::new()
            },
        ]
    );
    assert!(model.known_breakpoints(0).is_empty());
}

#[test]
fn options_change_only_through_the_checks_the_files_options_went_through() {
    let mut model = model();
    let file_options = model.options().clone();
    assert_eq!(file_options.stop, 10.0);

    let mut bad = file_options.clone();
    bad.rtol = 0.0;
    assert_eq!(
        model.set_options(bad),
        Err(OverrideError::Invalid {
            option: "rtol",
            message: "must lie in (0, 1), got 0".into()
        })
    );
    assert_eq!(model.options(), &file_options);

    let rk4 = OptionOverrides {
        solver: Some("rk4".into()),
        ..Default::default()
    };
    assert_eq!(
        model.apply_overrides(&rk4).unwrap_err().flag_message(),
        "--step: solver `rk4` is fixed-step: give `step`"
    );
    assert_eq!(model.options(), &file_options);

    // Accepted options are what the next run runs with: the grid 0, 0.25, ..., 1.
    let mut short = file_options.clone();
    short.stop = 1.0;
    short.output_step = Some(0.25);
    model.set_options(short).unwrap();
    let euler = OptionOverrides {
        solver: Some("euler".into()),
        step: Some(0.125),
        ..Default::default()
    };
    model.apply_overrides(&euler).unwrap();
    assert_eq!(model.options().solver, SolverKind::Euler);
    let mut rec = MemoryRecorder::new();
    simulate(&mut model, &mut rec).unwrap();
    assert_eq!(rec.t, [0.0, 0.25, 0.5, 0.75, 1.0]);
}

#[test]
fn the_budgets_against_the_models_delays_are_still_checked_at_the_run() {
    // Valid options alone (max_step 1 gives 10 steps over [0, 10], within 30), but the delay
    // of 0.25 bounds every step: at least 10 / 0.25 = 40 steps.
    let mut model = compile_str(
        "blocks:\n  w: {type: sine}\n  d: {type: transport_delay, delay: 0.25, in: [w]}\nrecord: [d]\n",
        &[],
        &blocksim::registry(),
    )
    .unwrap();
    let mut options = model.options().clone();
    options.max_step = Some(1.0);
    options.max_steps = 30;
    model.set_options(options).unwrap();
    let e = simulate(&mut model, &mut MemoryRecorder::new()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "diagram.yaml:3: block `d`, parameter `delay`: the delay 2.5e-1 limits every step, so [0, 10] takes at least 40 steps, more than the step budget max_steps = 30; raise `max_steps` in `simulation:` (or --max-steps) if that many are meant"
    );
}

fn compile_error(yaml: &str) -> String {
    match compile_str(yaml, &[], &blocksim::registry()) {
        Ok(_) => panic!("compiled: {yaml}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn option_errors_are_located_at_the_options_line() {
    // Block style: the line of `rtol:`.
    assert_eq!(
        compile_error("simulation:\n  stop: 1\n  rtol: 2\nblocks: {}\n"),
        "diagram.yaml:3: simulation option `rtol`: must lie in (0, 1), got 2"
    );
    // A flow map: the section's line.
    assert_eq!(
        compile_error("blocks: {}\nsimulation: {start: 5, stop: 1}\n"),
        "diagram.yaml:2: simulation option `stop`: must be greater than start (5), got 1"
    );
    // An option at fault that the section does not write (stop's default 10): the section.
    assert_eq!(
        compile_error("blocks: {}\n\nsimulation:\n  start: 20\n"),
        "diagram.yaml:3: simulation option `stop`: must be greater than start (20), got 10"
    );
    // An expression that does not evaluate: its line.
    assert!(
        compile_error("simulation:\n  stop: 1\n  max_step: nope\nblocks: {}\n")
            .starts_with("diagram.yaml:3: simulation option `max_step`: "),
    );
}

#[test]
fn set_parameter_locates_option_errors_as_compile_does() {
    // The blocks are replaced in place (same structure), and the options evaluated again.
    let mut sim = Simulation::from_str(
        "params: {tol: 1e-6}\nsimulation:\n  stop: 1\n  rtol: tol\nblocks:\n  c: {type: constant, value: tol}\nrecord: [c]\n",
        &blocksim::registry(),
    )
    .unwrap();
    sim.set_parameter("tol", 1e-8).unwrap();
    assert_eq!(sim.recompiles(), 0);
    assert_eq!(sim.options().rtol, 1e-8);
    assert_eq!(
        sim.set_parameter("tol", 2.0).unwrap_err().to_string(),
        "diagram.yaml:4: simulation option `rtol`: must lie in (0, 1), got 2"
    );
    // Refused: the simulation keeps its previous values.
    assert_eq!(sim.options().rtol, 1e-8);
}

/// `block_named` answers the index whose `block` has that name, for each of the six blocks
/// written in `DIAGRAM`, and `None` for a name the diagram does not have.
#[test]
fn block_named_is_the_inverse_of_block_path() {
    let model = model();
    assert_eq!(model.num_blocks(), 6);
    for b in 0..model.num_blocks() {
        assert_eq!(model.block_named(model.block(b).path()), Some(b));
    }
    assert_eq!(model.block_named("nope"), None);
    assert_eq!(model.block_named("g/u"), None);
}
