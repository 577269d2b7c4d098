//! Structurally random diagrams: random block types from the registry, parameters from a hostile
//! set (0, negative, huge, NaN, inf, empty and non-numeric strings, lists, maps), random wiring
//! (dangling, doubled, out-of-range ports), random subsystem nesting written to temp files
//! (including files that include themselves). Every case must load, compile and run a short
//! simulation, or fail with a typed error: no panic, no hang.
//!
//! The run is bounded through the options, tighter than the engine's default budgets: stop <=
//! start + 1, min_step >= 1e-6, fixed step and max_step >= 1e-5, output_step >= 1e-4. The hardware blocks
//! (`tom1a*`) are left out: a random `log:` or `backend:` would touch files or the network.

use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

use blocksim_engine::compile::compile_file;
use blocksim_engine::registry::Registry;
use blocksim_engine::run::record::NullRecorder;
use blocksim_engine::run::sim::simulate_with;
use proptest::prelude::*;

mod scratch;
use scratch::Scratch;

/// Values a parameter may get, as YAML text.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "1",
    "2",
    "0.5",
    "1e300",
    "-1e300",
    "1e-300",
    ".nan",
    ".inf",
    "-.inf",
    "\"\"",
    "\"abc\"",
    "K",
    "\"2*K\"",
    "\"1/0\"",
    "\"K/(1+s)\"",
    "\"1/(1+s)\"",
    "\"s/(1+s)\"",
    "\"s^2\"",
    "[]",
    "[1, 2]",
    "[[1]]",
    "[[0, 1], [-1, -1]]",
    "{}",
    "true",
    "~",
    "\"++\"",
    "\"+-\"",
    "\"*/\"",
    "\"max\"",
    "\"min\"",
    "\"sub0.yaml\"",
    "\"sub1.yaml\"",
    "\"top.yaml\"",
];

/// Names used in `in:` and `record:` besides the generated blocks' own.
const DANGLING: &[&str] = &["nope", "b0.y", "b1.7", "b0.out2", "sub/x", "b0.", ".y", "u"];

/// A valid field set and input count for each standard type; blocks start from it and get
/// mutated, so that many cases get through compile and into the run.
fn template(kind: &str) -> (&'static [(&'static str, &'static str)], usize) {
    match kind {
        "constant" => (&[("value", "1")], 0),
        "pulse" => (&[("period", "0.3")], 0),
        "uniform_noise" | "gaussian_noise" => (&[("sample_time", "0.1")], 0),
        "gain" => (&[("gain", "K")], 1),
        "sum" => (&[("signs", "\"+-\"")], 2),
        "product" => (&[("ops", "\"**\"")], 2),
        "min_max" => (&[("function", "max")], 2),
        "integrator_limited" => (&[("lower", "-1"), ("upper", "1")], 1),
        "transfer_fcn" => (&[("tf", "\"1/(1+s)\"")], 1),
        "state_space" => (&[("a", "[[-1]]"), ("b", "[[1]]"), ("c", "[[1]]")], 1),
        "transport_delay" => (&[("delay", "0.1")], 1),
        "saturation" => (&[("lower", "-1"), ("upper", "1")], 1),
        "saturation_dynamic" | "switch" => (&[], 3),
        "relay" => (&[("on_point", "0.5"), ("off_point", "-0.5")], 1),
        "pid" => (
            &[("dof", "2"), ("upper", "1"), ("anti_windup", "clamping")],
            2,
        ),
        "fcn" => (&[("expr", "\"u1 - abs(u2)\""), ("inputs", "2")], 2),
        "lookup_1d" => (&[("breakpoints", "[0, 1]"), ("table", "[0, 2]")], 1),
        "lookup_2d" => (
            &[
                ("row_breakpoints", "[0, 1]"),
                ("column_breakpoints", "[0, 1]"),
                ("table", "[[0, 1], [2, 3]]"),
            ],
            2,
        ),
        "zero_order_hold" => (&[("sample_time", "0.1")], 1),
        "subsystem" => (&[("file", "sub0.yaml")], 1),
        "step" | "ramp" | "sine" | "clock" | "chirp" | "inport" => (&[], 0),
        _ => (&[], 1),
    }
}

#[derive(Clone, Debug)]
struct BlockGen {
    /// 0..=5: the template, wired to earlier blocks; 6..=7: the template with mutated
    /// fields; 8..=9: fields and wiring at random.
    mutate: u8,
    kind: usize,
    fields: Vec<(usize, usize)>,
    /// 0: no `in:`; 1: a list; 2: a map; 3: a single name.
    in_form: u8,
    inputs: Vec<usize>,
    port_names: Vec<usize>,
}

#[derive(Clone, Debug)]
struct FileGen {
    params: Vec<usize>,
    sim: Vec<(usize, usize)>,
    blocks: Vec<BlockGen>,
    record: Vec<usize>,
}

const SIM_KEYS: &[&str] = &[
    "start",
    "stop",
    "solver",
    "rtol",
    "atol",
    "max_step",
    "min_step",
    "initial_step",
    "step",
    "output_step",
    "zero_crossing_interval",
    "stpo",
];
const SIM_VALUES: &[&str] = &[
    "0", "1", "0.5", "-1", ".nan", ".inf", "1e-300", "1e300", "1e-3", "0.01", "dopri5", "rk4",
    "euler", "rk5", "\"\"", "K", "[1]",
];
const PORT_NAMES: &[&str] = &[
    "u", "in1", "in2", "in3", "up", "lo", "0", "1", "7", "bulb", "x",
];

fn block_gen(n_kinds: usize) -> impl Strategy<Value = BlockGen> {
    (
        0..10u8,
        0..n_kinds,
        prop::collection::vec((0..16usize, 0..VALUES.len()), 0..5),
        0..4u8,
        prop::collection::vec(0..16usize, 0..4),
        prop::collection::vec(0..PORT_NAMES.len(), 0..4),
    )
        .prop_map(
            |(mutate, kind, fields, in_form, inputs, port_names)| BlockGen {
                mutate,
                kind,
                fields,
                in_form,
                inputs,
                port_names,
            },
        )
}

fn file_gen(n_kinds: usize) -> impl Strategy<Value = FileGen> {
    (
        prop::collection::vec(0..VALUES.len(), 1..3),
        prop::collection::vec((0..SIM_KEYS.len(), 0..SIM_VALUES.len()), 0..3),
        prop::collection::vec(block_gen(n_kinds), 0..8),
        // Mostly existing blocks (indices below 12), now and then a dangling name.
        prop::collection::vec(0..13usize, 0..4),
    )
        .prop_map(|(params, sim, blocks, record)| FileGen {
            params,
            sim,
            blocks,
            record,
        })
}

/// The block types a diagram may use: the registry's, without the hardware ones, plus
/// `subsystem` (listed by the registry) and the markers.
fn kinds(registry: &Registry) -> Vec<&'static str> {
    registry
        .names()
        .filter(|n| !n.starts_with("tom1a"))
        .collect()
}

/// A signal name for index `i` among `n` blocks: an existing block (often) or a dangling one.
fn signal(i: usize, n: usize) -> String {
    if n > 0 && i < 12 {
        format!("b{}", i % n)
    } else {
        DANGLING[i % DANGLING.len()].to_string()
    }
}

fn render(file: &FileGen, kinds: &[&str], registry: &Registry) -> String {
    let mut y = String::new();
    if !file.params.is_empty() {
        y.push_str("params:\n");
        for (i, v) in file.params.iter().enumerate() {
            // The first is `K`, which several values refer to; `K: K` is a cycle.
            // Four in five are a plain number.
            let value = if *v % 5 != 0 { "2" } else { VALUES[*v] };
            y.push_str(&format!("  {}: {value}\n", if i == 0 { "K" } else { "L" }));
        }
    }
    if !file.sim.is_empty() {
        y.push_str("simulation:\n");
        for (k, v) in &file.sim {
            // Two in three get a sane value for their key (a misspelt key is always hostile).
            const SANE: &[&str] = &[
                "0", "1", "dopri5", "1e-3", "1e-6", "0.1", "1e-6", "1e-3", "0.01", "0.01", "2",
            ];
            let value = match SANE.get(*k) {
                Some(sane) if *v % 3 != 0 => sane,
                _ => SIM_VALUES[*v],
            };
            // The misspelt key only with one value in SIM_VALUES.len().
            let key = if *k == SIM_KEYS.len() - 1 && *v != 0 {
                SIM_KEYS[1]
            } else {
                SIM_KEYS[*k]
            };
            y.push_str(&format!("  {key}: {value}\n"));
        }
    }
    y.push_str("blocks:\n");
    if file.blocks.is_empty() {
        y.push_str("  {}\n");
    }
    let n = file.blocks.len();
    for (b, block) in file.blocks.iter().enumerate() {
        let kind = kinds[block.kind % kinds.len()];
        y.push_str(&format!("  b{b}:\n    type: {kind}\n"));
        // Field names: the type's documented ones, sometimes a misspelt one.
        let docs: Vec<&str> = registry
            .get(kind)
            .map(|t| t.params.iter().map(|p| p.name).collect())
            .unwrap_or_default();
        let (fields, arity) = template(kind);
        if block.mutate <= 7 {
            for (k, (name, value)) in fields.iter().enumerate() {
                let value = match block.fields.get(k) {
                    Some((_, v)) if block.mutate >= 6 => VALUES[*v],
                    _ => value,
                };
                y.push_str(&format!("    {name}: {value}\n"));
            }
            if block.mutate <= 5 && arity > 0 {
                // Earlier blocks (no algebraic loop unless an earlier one feeds through), or
                // the block itself now and then.
                let list: Vec<String> = (0..arity)
                    .map(|k| {
                        let i = block.inputs.get(k).copied().unwrap_or(k);
                        if b == 0 {
                            "b0".to_string()
                        } else {
                            format!("b{}", i % b)
                        }
                    })
                    .collect();
                y.push_str(&format!("    in: [{}]\n", list.join(", ")));
            } else if arity > 0 {
                let list: Vec<String> = block.inputs.iter().map(|&i| signal(i, n)).collect();
                y.push_str(&format!("    in: [{}]\n", list.join(", ")));
            }
            continue;
        }
        let mut seen = Vec::new();
        for (f, v) in &block.fields {
            let name = if docs.is_empty() || *f >= docs.len() + 2 {
                if *f % 5 == 0 {
                    "tme"
                } else {
                    continue;
                }
            } else {
                docs[f % docs.len()]
            };
            if seen.contains(&name) {
                continue;
            }
            seen.push(name);
            y.push_str(&format!("    {name}: {}\n", VALUES[*v]));
        }
        match block.in_form {
            1 => {
                let list: Vec<String> = block.inputs.iter().map(|&i| signal(i, n)).collect();
                y.push_str(&format!("    in: [{}]\n", list.join(", ")));
            }
            2 => {
                y.push_str("    in: {");
                let mut used = Vec::new();
                for (p, &i) in block
                    .port_names
                    .iter()
                    .zip(block.inputs.iter().chain([&0].into_iter().cycle()))
                {
                    if used.contains(p) {
                        continue;
                    }
                    used.push(*p);
                    y.push_str(&format!("\"{}\": {}, ", PORT_NAMES[*p], signal(i, n)));
                }
                y.push_str("}\n");
            }
            3 => y.push_str(&format!(
                "    in: {}\n",
                signal(block.inputs.first().copied().unwrap_or(0), n)
            )),
            _ => {}
        }
    }
    if !file.record.is_empty() {
        let list: Vec<String> = file.record.iter().map(|&i| signal(i, n)).collect();
        y.push_str(&format!("record: [{}]\n", list.join(", ")));
    }
    y
}

/// Load, compile and run with a bounded horizon; every failure must be a typed error.
fn exercise(path: &Path, registry: &Registry) {
    let mut model = match compile_file(path, &[], registry) {
        Ok(m) => m,
        Err(e) => {
            assert!(!e.to_string().is_empty());
            return;
        }
    };
    let mut options = model.options().clone();
    options.stop = options.stop.min(options.start + 1.0);
    options.min_step = Some(options.min_step.unwrap_or(0.0).max(1e-6));
    if let Some(step) = options.step.as_mut() {
        *step = step.max(1e-5);
    }
    if let Some(max) = options.max_step.as_mut() {
        *max = max.max(1e-5);
    }
    if let Some(out) = options.output_step.as_mut() {
        *out = out.max(1e-4);
    }
    if let (Some(min), Some(max)) = (options.min_step, options.max_step) {
        options.max_step = Some(max.max(min));
    }
    if let Err(e) = model.set_options(options) {
        assert!(!e.at(path).to_string().is_empty());
        return;
    }
    if let Err(e) = simulate_with(&mut model, &mut NullRecorder, None) {
        assert!(!e.to_string().is_empty());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, max_shrink_iters: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_diagrams_fail_only_with_typed_errors(
        top in file_gen(64),
        sub0 in file_gen(64),
        sub1 in file_gen(64),
        sub0_ports in 0..3usize,
    ) {
        let registry = blocksim::registry();
        let kinds = kinds(&registry);
        // Removed also when the case fails (prop_assert returns early), so shrinking leaves
        // no directory per case tried.
        let dir = Scratch::new("hostile");
        // sub0 gets inport/outport markers so that subsystems sometimes wire up; sub1 may
        // include sub0, itself or the top file (through `file:` values in VALUES).
        let mut sub0_text = render(&sub0, &kinds, &registry);
        if sub0_ports > 0 && !sub0.blocks.is_empty() {
            sub0_text = sub0_text.replacen(
                "blocks:\n",
                "blocks:\n  u: {type: inport}\n  y: {type: outport, in: [u]}\n",
                1,
            );
            if sub0_ports == 2 {
                sub0_text = sub0_text.replace("\n  {}\n", "\n");
            }
        }
        let files = [
            ("top.yaml", render(&top, &kinds, &registry)),
            ("sub0.yaml", sub0_text),
            ("sub1.yaml", render(&sub1, &kinds, &registry)),
        ];
        for (name, text) in &files {
            std::fs::write(dir.join(name), text).unwrap();
        }
        let path = dir.join("top.yaml");
        let (tx, rx) = mpsc::channel();
        let worker_path = path.clone();
        std::thread::spawn(move || {
            let registry = blocksim::registry();
            let result = std::panic::catch_unwind(|| exercise(&worker_path, &registry));
            let _ = tx.send(result.is_ok());
        });
        let outcome = rx.recv_timeout(Duration::from_secs(20));
        let texts = files.iter().map(|(n, t)| format!("--- {n}\n{t}")).collect::<Vec<_>>().join("");
        match outcome {
            Ok(true) => {}
            Ok(false) => prop_assert!(false, "panicked on:\n{}", texts),
            Err(_) => prop_assert!(false, "no answer within 20 s (a hang) on:\n{}", texts),
        }
    }
}

/// A recorder that only counts rows (memory must not grow with the horizon either way).
struct CountingRecorder(usize);

impl blocksim_engine::run::record::Recorder for CountingRecorder {
    fn start(&mut self, _names: &[String]) -> std::io::Result<()> {
        Ok(())
    }
    fn row(&mut self, _t: f64, _values: &[f64]) -> std::io::Result<()> {
        self.0 += 1;
        Ok(())
    }
}

#[test]
fn delay_history_stays_bounded_over_long_horizons() {
    let dir = Scratch::new("long");
    let path = dir.join("delay.yaml");
    std::fs::write(
        &path,
        "simulation: {rtol: 1e-6}\nblocks:\n  w: {type: sine, frequency: 2}\n  p: {type: pulse, period: 3.7}\n  \
         s: {type: sum, signs: \"+-\", in: [w, y]}\n  d: {type: transport_delay, delay: 0.7, in: [s]}\n  \
         y: {type: transfer_fcn, tf: \"1/(1 + 2*s)\", in: [d]}\n  d2: {type: transport_delay, delay: 1.3, in: [p]}\nrecord: [y, d2]\n",
    )
    .unwrap();
    let registry = blocksim::registry();
    let mut segments = Vec::new();
    for stop in [1e3, 1e4] {
        let mut model = compile_file(&path, &[], &registry).unwrap();
        let mut options = model.options().clone();
        options.stop = stop;
        options.max_step = Some(0.05);
        let mut rec = CountingRecorder(0);
        model.set_options(options).unwrap();
        let stats = simulate_with(&mut model, &mut rec, None).unwrap();
        assert!(rec.0 as f64 >= stop / 0.05, "{} rows over {stop} s", rec.0);
        segments.push(stats.max_history_segments);
    }
    // The history spans the longest delay: the same few dozen segments however long the run.
    assert!(segments[0] > 0 && segments[0] < 1000, "{segments:?}");
    assert!(
        segments[1] <= segments[0] + 2,
        "history grew with the horizon: {segments:?}"
    );
}

/// SIGINT in the middle of `blocksim run --out`: the file holds the previous result or a
/// complete new one, never a torn one.
#[test]
fn interrupted_run_leaves_previous_or_complete_output() {
    let dir = Scratch::new("sigint");
    let path = dir.join("long.yaml");
    std::fs::write(
        &path,
        "simulation: {stop: 2000, output_step: 0.01}\nblocks:\n  w: {type: sine}\n  \
         d: {type: transport_delay, delay: 0.3, in: [w]}\n  y: {type: transfer_fcn, tf: \"1/(1+s)\", in: [d]}\nrecord: [y]\n",
    )
    .unwrap();
    let out = dir.join("out.csv");
    let previous = "t,y\n0.0,42.0\n";
    let mut leftovers = Vec::new();
    for delay_ms in [50u64, 200, 600] {
        std::fs::write(&out, previous).unwrap();
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_blocksim"))
            .arg("run")
            .arg(&path)
            .arg("--out")
            .arg(&out)
            .stdin(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        let status = std::process::Command::new("kill")
            .arg("-INT")
            .arg(child.id().to_string())
            .status()
            .unwrap();
        assert!(status.success());
        let _ = child.wait().unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        if text != previous {
            // A new result must be complete: header, rows to the stop time, final newline.
            assert!(
                text.starts_with("t,y\n") && text.ends_with('\n'),
                "torn output after SIGINT at {delay_ms} ms"
            );
            let last = text.lines().last().unwrap();
            let t: f64 = last.split(',').next().unwrap().parse().unwrap();
            assert_eq!(
                t, 2000.0,
                "torn output after SIGINT at {delay_ms} ms: last row {last}"
            );
        }
        for e in std::fs::read_dir(&dir).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            if name.contains(".tmp-") {
                leftovers.push(name.clone());
                let _ = std::fs::remove_file(dir.join(&name));
            }
        }
    }
    // Whenever SIGINT lands, the temporary file goes: the run ends through the stop flag, or,
    // before the run installs that handler, the one of main() removes it (there is none yet).
    assert!(
        leftovers.is_empty(),
        "SIGINT left temporary files: {leftovers:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// Hostile files of issue #13 (items 11 to 16). Each runs the CLI as a child process with a
// generous timeout, so that a hang or a stack overflow (an abort) fails the test instead of
// blocking or killing the suite.

/// What a `blocksim` child process did.
struct Outcome {
    /// None: killed by a signal (a stack overflow aborts with SIGABRT).
    code: Option<i32>,
    stderr: String,
    stdout: String,
}

/// Write `files` (name, text) into a fresh directory and run `blocksim ARGS` there (the first
/// file is the diagram, passed after `command`), killing it after `timeout`.
fn run_blocksim(
    tag: &str,
    files: &[(&str, String)],
    command: &str,
    extra: &[&str],
    timeout: Duration,
) -> Outcome {
    let dir = Scratch::new(&format!("hostile13-{tag}"));
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .arg(command)
        .arg(files[0].0)
        .args(extra)
        .current_dir(&dir)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Drain the pipes while waiting, so a chatty child cannot block on a full pipe.
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let out_reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = std::io::Read::read_to_end(&mut out, &mut s);
        s
    });
    let err_reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = std::io::Read::read_to_end(&mut err, &mut s);
        s
    });
    let deadline = std::time::Instant::now() + timeout;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("`blocksim {command}` on {tag} gave no answer within {timeout:?} (a hang)");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let stdout = String::from_utf8_lossy(&out_reader.join().unwrap()).into_owned();
    let stderr = String::from_utf8_lossy(&err_reader.join().unwrap()).into_owned();
    Outcome {
        code: status.code(),
        stderr,
        stdout,
    }
}

/// The child failed cleanly (exit 1, not a signal, not a panic) with a message containing
/// every fragment.
fn assert_clean_error(outcome: &Outcome, fragments: &[&str]) {
    assert_eq!(
        outcome.code,
        Some(1),
        "expected exit 1 with an error, got {:?}; stderr: {}",
        outcome.code,
        outcome.stderr
    );
    assert!(
        outcome.stderr.starts_with("error: ") && !outcome.stderr.contains("panicked"),
        "{}",
        outcome.stderr
    );
    for fragment in fragments {
        assert!(
            outcome.stderr.contains(fragment),
            "stderr lacks {fragment:?}: {}",
            outcome.stderr
        );
    }
}

const GENEROUS: Duration = Duration::from_secs(120);

/// Item 11: `"": 1` in a flow map hung every command (the source map's search for an empty
/// key never advanced).
#[test]
fn an_empty_key_is_an_error_not_a_hang() {
    let block = run_blocksim(
        "empty-field",
        &[("d.yaml", "blocks:\n  w: {type: step, \"\": 1}".into())],
        "check",
        &[],
        GENEROUS,
    );
    assert_clean_error(
        &block,
        &["d.yaml:2: block `w`: unknown field `` for a `step` block"],
    );
    let param = run_blocksim(
        "empty-param",
        &[("d.yaml", "params: {\"\": 1}\nblocks: {}\n".into())],
        "run",
        &[],
        GENEROUS,
    );
    assert_clean_error(&param, &["d.yaml:1: parameter ``: is not a valid name"]);
}

/// A constant of 1 through a chain of `n` unit gains, recorded at its end.
fn gain_chain(n: usize, simulation: &str) -> String {
    let mut text =
        format!("simulation: {simulation}\nblocks:\n  c: {{type: constant, value: 1}}\n");
    let mut prev = "c".to_string();
    for i in 0..n {
        text.push_str(&format!("  g{i}: {{type: gain, gain: 1, in: [{prev}]}}\n"));
        prev = format!("g{i}");
    }
    text.push_str(&format!("record: [{prev}]\n"));
    text
}

/// Item 12: a chain of 90 000 blocks overflowed the stack in the recursive Tarjan (exit 134).
/// Now it compiles and runs: every recorded value is the constant 1 (1 through unit gains).
#[test]
fn a_chain_of_90000_blocks_runs() {
    let outcome = run_blocksim(
        "chain",
        &[(
            "chain.yaml",
            gain_chain(90_000, "{stop: 2, output_step: 1}"),
        )],
        "run",
        &[],
        GENEROUS,
    );
    assert_eq!(outcome.code, Some(0), "{}", outcome.stderr);
    // (Times are the steps' ends within 1e-9 of the grid, so only the values are exact.)
    let rows: Vec<&str> = outcome.stdout.lines().collect();
    assert_eq!(rows[0], "t,g89999");
    let values: Vec<&str> = rows[1..]
        .iter()
        .map(|r| r.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(values, ["1.0", "1.0", "1.0"], "{}", outcome.stdout);
}

/// Item 12: a flat expression of 10^5 terms is a left-deep tree of 10^5 levels; walking it
/// overflowed the stack. Now the parser refuses trees taller than 500 levels, at the operator
/// that would make it 501 (in `1/(s+s+...)` the 500th `+` is at column 3 + 2 * 500).
#[test]
fn a_flat_expression_of_100000_terms_is_refused() {
    let sum = vec!["1"; 100_000].join("+");
    let outcome = run_blocksim(
        "flat-expr",
        &[("e.yaml", format!("params:\n  K: \"{sum}\"\nblocks: {{}}\n"))],
        "check",
        &[],
        GENEROUS,
    );
    assert_clean_error(
        &outcome,
        &["e.yaml:2: parameter `K`: expression too long: more than 500 operations in one chain"],
    );
    // The same in a transfer function (evaluated over polynomials in s).
    let tf = format!("1/({}+1)", vec!["s"; 100_000].join("+"));
    let outcome = run_blocksim(
        "flat-tf",
        &[(
            "t.yaml",
            format!("blocks:\n  c: {{type: constant, value: 1}}\n  t: {{type: transfer_fcn, tf: \"{tf}\", in: [c]}}\n"),
        )],
        "check",
        &[],
        GENEROUS,
    );
    assert_clean_error(
        &outcome,
        &[
            "t.yaml:3: block `t`, parameter `tf`: expression too long",
            "at column 1003",
        ],
    );
    // A message quotes the part of the expression around the fault, not 200 KB of it.
    assert!(
        outcome.stderr.len() < 1000,
        "{} bytes",
        outcome.stderr.len()
    );
}

/// Item 13: 500 KB of `[[[...]]]` took minutes in the YAML scanner (quadratic in the
/// nesting) before any check. Now a linear pre-pass refuses it where it passes 64 levels:
/// line 1, column 9 + 64 (after `blocks: `).
#[test]
fn deeply_nested_yaml_is_refused_where_it_gets_too_deep() {
    let depth = 250_000;
    let text = format!("blocks: {}{}\n", "[".repeat(depth), "]".repeat(depth));
    let outcome = run_blocksim("nested", &[("n.yaml", text)], "check", &[], GENEROUS);
    assert_clean_error(
        &outcome,
        &["n.yaml:1:73: lists and maps nested more than 64 levels deep"],
    );
}

/// Item 13: one block feeding 10^5 others took 26 s to compile (each wire checked against the
/// ones already there). It compiles and runs, every consumer getting the constant (2 * 3 for
/// the recorded last one). The time is measured in BENCHMARKS.md, not asserted.
#[test]
fn one_block_feeding_100000_others_runs() {
    let n = 100_000;
    let mut text = String::from(
        "simulation: {stop: 1, output_step: 1, max_blocks: 200000}\nblocks:\n  c: {type: constant, value: 3}\n",
    );
    for i in 0..n {
        text.push_str(&format!("  g{i}: {{type: gain, gain: 2, in: [c]}}\n"));
    }
    text.push_str(&format!("record: [g{}]\n", n - 1));
    let outcome = run_blocksim("fanout", &[("f.yaml", text)], "run", &[], GENEROUS);
    assert_eq!(outcome.code, Some(0), "{}", outcome.stderr);
    assert_eq!(
        outcome.stdout.lines().collect::<Vec<_>>(),
        ["t,g99999", "0.0,6.0", "1.0,6.0"]
    );
}

/// Eight files under 1 KB, each including the next ten times: 10^7 blocks once flattened.
fn subsystem_bomb() -> Vec<(&'static str, String)> {
    const NAMES: [&str; 8] = [
        "f0.yaml", "f1.yaml", "f2.yaml", "f3.yaml", "f4.yaml", "f5.yaml", "f6.yaml", "f7.yaml",
    ];
    let mut files = vec![(
        "top.yaml",
        "blocks:\n  c: {type: constant, value: 1}\n  s: {type: subsystem, file: f0.yaml, in: [c]}\nrecord: [s]\n"
            .to_string(),
    )];
    for (k, name) in NAMES.iter().enumerate() {
        let mut text = String::from("blocks:\n  u: {type: inport}\n");
        if k + 1 < NAMES.len() {
            for i in 0..10 {
                text.push_str(&format!(
                    "  s{i}: {{type: subsystem, file: {}, in: [u]}}\n",
                    NAMES[k + 1]
                ));
            }
            text.push_str("  y: {type: outport, in: [s0]}\n");
        } else {
            text.push_str("  y: {type: outport, in: [u]}\n");
        }
        assert!(text.len() < 1024);
        files.push((name, text));
    }
    files
}

/// Item 14: the subsystem bomb reached 10^6 blocks and 4.4 GB in 90 s. Loading now counts the
/// flattened blocks and stops at the 100 001st (the default `max_blocks`), naming the chain of
/// files it was reached through.
#[test]
fn a_subsystem_bomb_stops_at_the_block_limit() {
    let outcome = run_blocksim("bomb", &subsystem_bomb(), "check", &[], GENEROUS);
    assert_clean_error(
        &outcome,
        &[
            "the diagram has more than 100000 blocks with its subsystems flattened (reached through top.yaml -> f0.yaml -> f1.yaml -> f2.yaml -> f3.yaml -> f4.yaml -> f5.yaml -> f6.yaml -> f7.yaml)",
            "raise `max_blocks`",
        ],
    );
    // The limit is the user's: raised in the top file, the same bomb stops later, and a low
    // one stops a diagram of three blocks.
    let mut files = subsystem_bomb();
    files[0].1 = format!("simulation: {{max_blocks: 150000}}\n{}", files[0].1);
    let outcome = run_blocksim("bomb-raised", &files, "check", &[], GENEROUS);
    assert_clean_error(&outcome, &["more than 150000 blocks"]);
    let outcome = run_blocksim(
        "small-limit",
        &[("s.yaml", "simulation: {max_blocks: 2}\nblocks:\n  a: {type: constant, value: 1}\n  b: {type: constant, value: 1}\n  c: {type: constant, value: 1}\n".into())],
        "check",
        &[],
        GENEROUS,
    );
    assert_clean_error(
        &outcome,
        &["s.yaml:5: block `c`: the diagram has more than 2 blocks"],
    );
}

/// Item 15: a 1e-9 s delay was accepted and the run wrote gigabytes. Every step is at most
/// the delay, so over [0, 10] the run needs at least 10 / 1e-9 = 10^10 steps, more than the
/// default budget of 10^7: an error before the run, at the delay block, naming the option.
#[test]
fn a_tiny_delay_is_refused_before_the_run() {
    let text = "blocks:\n  w: {type: sine}\n  d: {type: transport_delay, delay: 1e-9, in: [w]}\nrecord: [d]\n";
    let outcome = run_blocksim(
        "tiny-delay",
        &[("d.yaml", text.into())],
        "run",
        &[],
        GENEROUS,
    );
    assert_clean_error(
        &outcome,
        &[
            "d.yaml:3: block `d`, parameter `delay`: the delay 1e-9 limits every step, so [0, 10] takes at least 10000000000 steps, more than the step budget max_steps = 10000000",
            "raise `max_steps`",
        ],
    );
    assert!(
        outcome.stdout.is_empty(),
        "rows were written: {}",
        outcome.stdout.len()
    );
}

/// Item 15: an `output_step` grid past the row budget (10^3 / 1e-7 + 1 rows) is an error
/// before the run; a budget the user sets is honoured both ways, in the file and from the
/// command line (11 rows on the grid of 0.1 over [0, 1]).
#[test]
fn the_row_budget_is_checked_before_the_run_and_can_be_raised() {
    let grid =
        "simulation: {stop: 1e3, output_step: 1e-7}\nblocks:\n  w: {type: sine}\nrecord: [w]\n";
    let outcome = run_blocksim("grid", &[("g.yaml", grid.into())], "run", &[], GENEROUS);
    assert_clean_error(
        &outcome,
        &["g.yaml:1: simulation option `output_step`: 0.0000001 gives 10000000001 rows over [0, 1000], more than the row budget max_rows = 1000000"],
    );
    let small = "simulation: {stop: 1, output_step: 0.1, max_rows: 10}\nblocks:\n  w: {type: constant, value: 2}\nrecord: [w]\n";
    let outcome = run_blocksim(
        "small-budget",
        &[("s.yaml", small.into())],
        "run",
        &[],
        GENEROUS,
    );
    assert_clean_error(
        &outcome,
        &["gives 11 rows over [0, 1], more than the row budget max_rows = 10"],
    );
    let outcome = run_blocksim(
        "raised",
        &[("s.yaml", small.into())],
        "run",
        &["--max-rows", "11"],
        GENEROUS,
    );
    assert_eq!(outcome.code, Some(0), "{}", outcome.stderr);
    assert_eq!(outcome.stdout.lines().count(), 12, "{}", outcome.stdout);
    // Without a grid a row per accepted step: a floor of two steps (max_step 50 over 100 s)
    // passes the check before the run, and the budget is spent during it (the integral of a
    // sine at rtol 1e-10 takes hundreds of steps).
    let every_step = "simulation: {stop: 100, max_rows: 5, max_step: 50, rtol: 1e-10}\nblocks:\n  w: {type: sine}\n  i: {type: integrator, in: [w]}\nrecord: [i]\n";
    let outcome = run_blocksim(
        "every-step",
        &[("e.yaml", every_step.into())],
        "run",
        &["--out", "e.csv"],
        GENEROUS,
    );
    assert_clean_error(&outcome, &["the row budget max_rows = 5 is spent"]);
    // And before the run when even the fewest steps would write too many rows.
    let outcome = run_blocksim(
        "every-step-floor",
        &[("e.yaml", every_step.replace("max_step: 50", "max_step: 10"))],
        "run",
        &[],
        GENEROUS,
    );
    assert_clean_error(&outcome, &["e.yaml:1: simulation option `max_step`: max_step = 10 limits every step, so recording every step over [0, 100] writes at least 11 rows, more than the row budget max_rows = 5"]);
}

/// Item 16: messages quote user text cut and escaped: an ANSI escape in a type name comes out
/// as `\u{1b}`, and a file that is one long scalar (as `/etc/passwd` is to YAML) is not
/// printed whole.
#[test]
fn messages_escape_control_characters_and_cut_long_quotes() {
    let outcome = run_blocksim(
        "ansi",
        &[(
            "a.yaml",
            "blocks:\n  w: {type: \"\\e[31mred\\e[0m\"}\n".into(),
        )],
        "check",
        &[],
        GENEROUS,
    );
    assert_clean_error(
        &outcome,
        &["a.yaml:2: block `w`: unknown block type `\\u{1b}[31mred\\u{1b}[0m`"],
    );
    assert!(!outcome.stderr.contains('\u{1b}'));
    let line = "root;x;0;0;root;/root;/bin/bash\n";
    let outcome = run_blocksim(
        "scalar",
        &[("p.yaml", line.repeat(2000))],
        "check",
        &[],
        GENEROUS,
    );
    assert_clean_error(
        &outcome,
        &[
            "p.yaml:1:1: invalid type: string \"root;x;0;0;root",
            "expected struct DiagramSpec",
        ],
    );
    assert!(
        outcome.stderr.len() < 400,
        "{} bytes: {}",
        outcome.stderr.len(),
        outcome.stderr
    );
}

/// Item 13: `blocks:` written as one flow map on one line was searched once per block for
/// the block's line (4·10^4 blocks: 20 s, quadratic). The section's keys are indexed once; a
/// fault in the last of 10^5 + 2 blocks is still reported at its block and line. The time is
/// measured in BENCHMARKS.md, not asserted.
#[test]
fn a_one_line_flow_map_of_100000_blocks_is_located() {
    let n = 100_000;
    let blocks: Vec<String> = (0..n)
        .map(|i| format!("g{i}: {{type: gain, gain: 1, in: [c]}}"))
        .collect();
    let text = format!(
        "simulation: {{max_blocks: 200000}}\nblocks: {{c: {{type: constant, value: 1}}, {}, bad: {{type: gain, gian: 1, in: [c]}}}}\n",
        blocks.join(", ")
    );
    let outcome = run_blocksim("flow-map", &[("f.yaml", text)], "check", &[], GENEROUS);
    assert_clean_error(
        &outcome,
        &["f.yaml:2: block `bad`: unknown field `gian` for a `gain` block"],
    );
}
