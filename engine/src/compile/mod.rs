//! Compile: a loaded [`Diagram`] -> a [`Model`] the run loop can execute without any name
//! lookup: flat signal and state arrays, per-block offsets, the execution order, the transport
//! delays and the sample times (the breakpoints known in advance the run asks each block for,
//! one at a time).
//!
//! The graph checks happen here: algebraic loops are the strongly connected components of the
//! direct-feedthrough graph (petgraph's Kosaraju, which is iterative: its Tarjan recurses once
//! per block and overflowed the stack on a chain of 90 000 blocks), reported with the blocks on
//! one cycle. Everything here is linear in blocks plus wires: one block feeding 10^5 others
//! took 26 s when each wire was checked against the ones already there.

pub mod options;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use petgraph::graph::{DiGraph, NodeIndex};

use crate::block::{Block, Ports, SampleTime, TransportDelay};
use crate::compile::options::{OptionOverrides, OverrideError, SimOptions};
use crate::error::{Error, Location, Result};
use crate::load::expr::Scope;
use crate::load::registry::Registry;
use crate::load::spec::PlotSpec;
use crate::load::{self, Diagram, SignalRef};

/// What the run loop needs to know about a transport delay.
#[derive(Clone, Debug)]
pub(crate) struct DelayInfo {
    /// The delay's block.
    pub(crate) block: usize,
    /// The delay in seconds, >= 0 (0: a direct-feedthrough wire); a variable delay's largest.
    pub(crate) delay: f64,
    /// The output until `start + delay`.
    pub(crate) initial: f64,
    /// Signal index of the delay's input.
    pub(crate) input: usize,
    /// A variable transport delay: the signal of its delay input (`delay` is its largest).
    pub(crate) lag_input: Option<usize>,
}

/// The name, type, ports and place in its file of one block of a compiled diagram
/// ([`Model::block`]), for messages and reports.
#[derive(Clone, Debug)]
pub struct BlockInfo {
    pub(crate) path: String,
    pub(crate) kind: String,
    pub(crate) ports: Ports,
    pub(crate) at: Location,
}

impl BlockInfo {
    /// The block's scoped name: `ctrl/Ci` for block `Ci` of subsystem `ctrl`, as signals and
    /// messages name it.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The block's type name as written in the file (`gain`, `transfer_fcn`, ...).
    pub fn kind(&self) -> &str {
        &self.kind
    }

    /// The block's ports: input and output names in port order, its number of states and of
    /// zero-crossing functions, which inputs it reads directly.
    pub fn ports(&self) -> &Ports {
        &self.ports
    }

    /// Where the block is written (its file and line).
    pub fn at(&self) -> &Location {
        &self.at
    }
}

/// A switching time a block declares before the run (a step's time, a pulse's edges), with
/// the images of its jump through the transport delays it reaches first
/// ([`Model::known_breakpoints`]).
#[derive(Clone, Debug, PartialEq)]
pub struct KnownBreakpoint {
    /// The block that switches.
    pub block: usize,
    /// When, in seconds.
    pub t: f64,
    /// `(t + D, delay block)` for every transport delay of positive `D` the block's output
    /// reaches without passing through another delay, in delay order: where the jump arrives
    /// next. The run follows each image further through the delays after it.
    pub images: Vec<(f64, usize)>,
}

/// A compiled diagram: the blocks as flat arrays of states, signals and zero crossings with
/// their execution order, transport delays, sample times and run options, ready to run
/// ([`crate::run::sim::simulate`]) or linearize ([`crate::linear`]) without any name lookup.
///
/// Blocks are numbered `0..num_blocks()` in the order the loader built them, signals
/// `0..num_signals()` (block by block, each block's outputs in port order) and states
/// `0..num_states()` the same way. Its options are always valid ([`SimOptions::validate`]):
/// they change only through [`Model::set_options`] and [`Model::apply_overrides`], which check
/// them.
pub struct Model {
    pub(crate) name: String,
    pub(crate) file: PathBuf,
    /// Every file the diagram was read from (canonical; the top level first).
    pub(crate) files: Vec<PathBuf>,
    /// The evaluated top-level parameters.
    pub(crate) scope: Scope,
    /// The run options; valid (see the type's documentation).
    pub(crate) options: SimOptions,
    pub(crate) blocks: Vec<Box<dyn Block>>,
    pub(crate) info: Vec<BlockInfo>,
    /// Block `b`'s states are `x[state_offset[b]..state_offset[b + 1]]`.
    pub(crate) state_offset: Vec<usize>,
    /// Block `b`'s outputs are `signals[output_offset[b]..output_offset[b + 1]]`.
    pub(crate) output_offset: Vec<usize>,
    /// Block `b`'s inputs are `signals[input_signal[i]]` for `i` in
    /// `input_offset[b]..input_offset[b + 1]`.
    pub(crate) input_offset: Vec<usize>,
    pub(crate) input_signal: Vec<usize>,
    /// Block `b`'s zero crossings are `z[zc_offset[b]..zc_offset[b + 1]]`.
    pub(crate) zc_offset: Vec<usize>,
    /// The order outputs are computed in (every block, inputs before the blocks that read them
    /// directly).
    pub(crate) order: Vec<usize>,
    /// Blocks with states, in order.
    pub(crate) stateful: Vec<usize>,
    /// Blocks with zero crossings.
    pub(crate) with_zc: Vec<usize>,
    pub(crate) delays: Vec<DelayInfo>,
    /// `delay_of[b]` is the index into `delays` of block `b`, if it is one.
    pub(crate) delay_of: Vec<Option<usize>>,
    /// Discrete blocks and their sample times.
    pub(crate) discrete: Vec<(usize, SampleTime)>,
    /// The order of a sample hit (Simulink's): every block as `(block, index into discrete or
    /// u32::MAX)`, inputs before readers through direct feedthrough *and* through the inputs
    /// of discrete blocks (a hold samples what the hold before it put out at the same hit);
    /// where data do not decide, faster rates first, then the execution order. See
    /// [`sample_order`].
    pub(crate) sample_order: Vec<(usize, u32)>,
    /// For each block: the delays its output reaches without passing through another delay.
    pub(crate) downstream_delays: Vec<Vec<usize>>,
    /// For each block: the delays of `downstream_delays[b]` it reaches through direct
    /// feedthrough only (sorted), where a jump of its output arrives still a jump.
    pub(crate) sharp_downstream_delays: Vec<Vec<usize>>,
    /// Recorded signals: (column name, signal index).
    pub(crate) record: Vec<(String, usize)>,
    /// Every name a signal answers to -> signal index.
    pub(crate) signal_names: HashMap<String, usize>,
    /// signal index -> (block, port).
    pub(crate) signal_owner: Vec<(usize, usize)>,
    pub(crate) plot: Option<PlotSpec>,
}

impl Model {
    /// The diagram's `name:`, or its file's path when it has none.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The top-level file, as given to the loader (a diagram given as a string is
    /// [`STRING_DIAGRAM`]).
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// Every file the diagram was read from, canonical, each once: the top file first, then
    /// its subsystem files. What a host watches for changes, and what a result must never be
    /// written over.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// The top-level parameters (`params:` after `--set` overrides), evaluated, in definition
    /// order.
    pub fn parameters(&self) -> impl ExactSizeIterator<Item = (&str, f64)> + '_ {
        self.scope.values.iter().map(|(k, v)| (k.as_str(), *v))
    }

    /// The run options: the `simulation:` section evaluated, with any change made since
    /// through [`Model::set_options`] or [`Model::apply_overrides`]. Always valid.
    pub fn options(&self) -> &SimOptions {
        &self.options
    }

    /// Replace the run options with `options` when they pass [`SimOptions::validate`] (the
    /// check the file's own options went through); otherwise keep the old ones and say which
    /// option is at fault and why ([`OverrideError::Invalid`]).
    pub fn set_options(&mut self, options: SimOptions) -> std::result::Result<(), OverrideError> {
        options
            .validate()
            .map_err(|(option, message)| OverrideError::Invalid { option, message })?;
        self.options = options;
        Ok(())
    }

    /// Apply `overrides` (the command line's `run` flags, a host's keywords) to the run
    /// options for good, checked as a whole by [`SimOptions::with_overrides`]; on an error the
    /// options stay as they were.
    pub fn apply_overrides(
        &mut self,
        overrides: &OptionOverrides,
    ) -> std::result::Result<(), OverrideError> {
        self.options = self.options.with_overrides(overrides)?;
        Ok(())
    }

    /// The names of `record:`, in column order: the columns a run writes after `t`.
    pub fn recorded(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.record.iter().map(|(name, _)| name.as_str())
    }

    /// The diagram's `plot:` section, if it has one.
    pub fn plot(&self) -> Option<&PlotSpec> {
        self.plot.as_ref()
    }

    /// How many blocks the diagram has once flattened (`inport`/`outport` markers and
    /// subsystems are not blocks: they became wires and scoped names).
    pub fn num_blocks(&self) -> usize {
        self.blocks.len()
    }

    /// The index of the block with scoped name `path` (`ctrl/Ci`), for [`Model::block`],
    /// [`Model::inputs`] and [`Model::states_of`]; `None` when the diagram has no such block.
    pub fn block_named(&self, path: &str) -> Option<usize> {
        self.info.iter().position(|info| info.path == path)
    }

    /// The name, type, ports and place of block `b` (`b < num_blocks()`, else a panic).
    pub fn block(&self, b: usize) -> &BlockInfo {
        &self.info[b]
    }

    /// The number of continuous states (the length of the state vector `x`).
    pub fn num_states(&self) -> usize {
        *self.state_offset.last().unwrap_or(&0)
    }

    /// The number of signals: every output of every block.
    pub fn num_signals(&self) -> usize {
        *self.output_offset.last().unwrap_or(&0)
    }

    /// The number of zero-crossing functions of all blocks together.
    pub fn num_zero_crossings(&self) -> usize {
        *self.zc_offset.last().unwrap_or(&0)
    }

    /// Where block `b`'s states are in the state vector `x`: `x[model.states_of(b)]`.
    pub fn states_of(&self, b: usize) -> std::ops::Range<usize> {
        self.state_offset[b]..self.state_offset[b + 1]
    }

    /// Every block's initial state, in state order (`x.len() == num_states()`): the state a
    /// run starts from.
    pub fn initial_state(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.num_states()];
        for (b, block) in self.blocks.iter().enumerate() {
            block.initial_state(&mut x[self.states_of(b)]);
        }
        x
    }

    /// The signals block `b` reads, one per input port in port order (signal indices: see
    /// [`Model::signal_source`], [`Model::signal_name`]).
    pub fn inputs(&self, b: usize) -> &[usize] {
        &self.input_signal[self.input_offset[b]..self.input_offset[b + 1]]
    }

    /// The block and output port that drive `signal`.
    pub fn signal_source(&self, signal: usize) -> (usize, usize) {
        self.signal_owner[signal]
    }

    /// The order a run computes the blocks' outputs in: every block once, each after the
    /// blocks it reads through direct feedthrough.
    pub fn execution_order(&self) -> &[usize] {
        &self.order
    }

    /// The transport delays (fixed and variable): `(block, delay)` in block order, the delay
    /// in seconds (a variable delay's largest) with its initial output.
    pub fn transport_delays(&self) -> impl ExactSizeIterator<Item = (usize, TransportDelay)> + '_ {
        self.delays.iter().map(|d| {
            (
                d.block,
                TransportDelay {
                    delay: d.delay,
                    initial: d.initial,
                },
            )
        })
    }

    /// The discrete blocks and their sample times, in block order.
    pub fn sample_times(&self) -> &[(usize, SampleTime)] {
        &self.discrete
    }

    /// The discrete blocks in the order a sample hit updates them (Simulink's): each after
    /// the blocks whose values at the hit it reads, faster rates first where the wiring does
    /// not decide, then the execution order.
    pub fn sample_hit_order(&self) -> impl Iterator<Item = usize> + '_ {
        self.sample_order
            .iter()
            .filter(|&&(_, k)| k != u32::MAX)
            .map(|&(b, _)| b)
    }

    /// The switching times the blocks declare before the run (`Block::next_breakpoint` from
    /// the start time on, up to `stop`), at most `per_block` of each, block by block in
    /// increasing time, each with its first images through the delays downstream
    /// ([`KnownBreakpoint::images`]). The run itself asks for them one at a time and follows
    /// the images to any depth; this is what can be listed in advance (`blocksim check`).
    pub fn known_breakpoints(&self, per_block: usize) -> Vec<KnownBreakpoint> {
        let (start, stop) = (self.options.start, self.options.stop);
        let mut known = Vec::new();
        for (b, block) in self.blocks.iter().enumerate() {
            let mut after = start;
            let mut listed = 0;
            while let Some(t) = block.next_breakpoint(after) {
                // A block that does not move past `after` (or answers NaN) ends its list.
                if t.is_nan() || t <= after || t > stop || listed == per_block {
                    break;
                }
                let images = self.downstream_delays[b]
                    .iter()
                    .map(|&d| (t + self.delays[d].delay, self.delays[d].block))
                    .collect();
                known.push(KnownBreakpoint {
                    block: b,
                    t,
                    images,
                });
                listed += 1;
                after = t;
            }
        }
        known
    }

    /// The signal index of a name (`blk`, `blk.port`, `sub/inner`, a subsystem output).
    pub fn signal(&self, name: &str) -> Option<usize> {
        self.signal_names.get(name.trim()).copied()
    }

    /// A display name for a signal index: `blk` for a block's first output, `blk.port` for
    /// the others.
    pub fn signal_name(&self, signal: usize) -> String {
        let (b, p) = self.signal_owner[signal];
        let info = &self.info[b];
        if p == 0 {
            info.path.clone()
        } else {
            format!("{}.{}", info.path, info.ports.outputs[p])
        }
    }

    /// The model's step and row budgets (`max_steps`, `max_rows` of its options) against what
    /// the model itself bounds steps by: every step is at most the smallest positive delay,
    /// and lands on every sample hit. A run with these options that must overspend a budget
    /// fails with this error, naming the block, before it starts; `blocksim check` reports it
    /// the same way without running.
    pub fn check_budgets(&self) -> Result<()> {
        self.check_budgets_with(&self.options)
    }

    /// [`Model::check_budgets`] with a run's own options (the model's, overridden for one run).
    pub(crate) fn check_budgets_with(&self, options: &SimOptions) -> Result<()> {
        let delays = self
            .delays
            .iter()
            .filter(|d| d.delay > 0.0)
            .map(|d| (d.delay, d.block, "delay", "the delay"));
        let samples = self
            .discrete
            .iter()
            .map(|(b, ts)| (ts.period, *b, "sample_time", "the sample time"));
        let floor = delays.chain(samples).min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((floor, block, param, what)) = floor else {
            return Ok(());
        };
        options
            .check_step_floor(floor, &|| format!("{what} {floor:e}"))
            .map_err(|message| Error::Block {
                at: self.info[block].at.clone(),
                block: self.info[block].path.clone(),
                param: Some(param.into()),
                message,
            })
    }
}

/// Load and compile a diagram file with `--set` overrides.
pub fn compile_file(
    path: &Path,
    overrides: &[(String, String)],
    registry: &Registry,
) -> Result<Model> {
    let diagram = load::load(path, overrides, registry)?;
    compile(diagram)
}

/// [`compile_file`] with `edit` applied to every file's spec as it is read (see
/// [`load::load_with`]).
pub fn compile_file_with(
    path: &Path,
    overrides: &[(String, String)],
    registry: &Registry,
    edit: &dyn Fn(&mut crate::load::spec::DiagramSpec),
) -> Result<Model> {
    compile(load::load_with(path, overrides, registry, edit)?)
}

/// Load and compile the diagram at `path` of `source` (every file read through it), with
/// `--set` overrides and `edit` applied to every file's spec (see [`load::load_from`]).
pub fn compile_from(
    source: &dyn crate::load::source::DiagramSource,
    path: &Path,
    overrides: &[(String, String)],
    registry: &Registry,
    edit: &dyn Fn(&mut crate::load::spec::DiagramSpec),
) -> Result<Model> {
    compile(load::load_from(source, path, overrides, registry, edit)?)
}

/// Load and compile a diagram given as text (named `diagram.yaml` in messages); it may
/// include no subsystem file (use [`compile_from`] with a [`crate::load::source::MemorySource`] for
/// that).
pub fn compile_str(
    yaml: &str,
    overrides: &[(String, String)],
    registry: &Registry,
) -> Result<Model> {
    let source = crate::load::source::MemorySource::new().with(STRING_DIAGRAM, yaml);
    compile_from(
        &source,
        Path::new(STRING_DIAGRAM),
        overrides,
        registry,
        &|_| {},
    )
}

/// The name a diagram given as a string has in messages.
pub const STRING_DIAGRAM: &str = "diagram.yaml";

/// For each block, the positive delays its output reaches along wires without passing through
/// another positive delay (sorted). A traversal per block would be quadratic (a chain of n
/// sums: each reaches all later ones); instead the sets are computed once per strongly
/// connected component of the wiring with the positive delays' outgoing wires cut, sinks first
/// (the reverse topological order `kosaraju_scc` returns), each component's set the union of its successors'.
fn downstream_delays(
    consumers: &[Vec<usize>],
    positive_delay: &dyn Fn(usize) -> Option<usize>,
) -> Vec<Vec<usize>> {
    let nb = consumers.len();
    let mut graph: DiGraph<usize, ()> = DiGraph::with_capacity(nb, nb);
    for b in 0..nb {
        graph.add_node(b);
    }
    for (b, cs) in consumers.iter().enumerate() {
        if positive_delay(b).is_none() {
            for &c in cs {
                graph.add_edge(NodeIndex::new(b), NodeIndex::new(c), ());
            }
        }
    }
    let sccs = petgraph::algo::kosaraju_scc(&graph);
    let mut scc_of = vec![0; nb];
    for (k, scc) in sccs.iter().enumerate() {
        for n in scc {
            scc_of[n.index()] = k;
        }
    }
    // What a wire into block c brings: c's own delay, or everything c's component reaches.
    fn reached_through(
        c: usize,
        positive_delay: &dyn Fn(usize) -> Option<usize>,
        scc_of: &[usize],
        reach: &[Vec<usize>],
        into: &mut Vec<usize>,
    ) {
        match positive_delay(c) {
            Some(d) => into.push(d),
            None => into.extend_from_slice(&reach[scc_of[c]]),
        }
    }
    let mut reach: Vec<Vec<usize>> = vec![Vec::new(); sccs.len()];
    for (k, scc) in sccs.iter().enumerate() {
        let mut set = Vec::new();
        for n in scc {
            for &c in &consumers[n.index()] {
                // Successor components come earlier in that order and are done; a consumer
                // in this same component adds only its own delay (none: delays are sinks here).
                if scc_of[c] != k || positive_delay(c).is_some() {
                    reached_through(c, positive_delay, &scc_of, &reach, &mut set);
                }
            }
        }
        set.sort_unstable();
        set.dedup();
        reach[k] = set;
    }
    (0..nb)
        .map(|b| {
            if positive_delay(b).is_none() {
                return reach[scc_of[b]].clone();
            }
            // A delay's own output: what its consumers reach.
            let mut set = Vec::new();
            for &c in &consumers[b] {
                reached_through(c, positive_delay, &scc_of, &reach, &mut set);
            }
            set.sort_unstable();
            set.dedup();
            set
        })
        .collect()
}

/// Put the blocks of `diagram` (the same file loaded again with other parameter values) into
/// `model` without compiling again, when nothing the compiled arrays and orders depend on has
/// changed: the same blocks with the same types, ports and wires, the same transport delays
/// and sample times. Returns the diagram back when something has (compile it then). The
/// options and parameters are taken from the new diagram and checked as compile checks them.
pub(crate) fn replace_blocks(model: &mut Model, diagram: Diagram) -> Result<Option<Diagram>> {
    let same = diagram.blocks.len() == model.blocks.len()
        && diagram.record.len() == model.record.len()
        && diagram.blocks.iter().enumerate().all(|(b, leaf)| {
            let info = &model.info[b];
            let (i0, i1) = (model.input_offset[b], model.input_offset[b + 1]);
            let wires = leaf.inputs.len() == i1 - i0
                && leaf
                    .inputs
                    .iter()
                    .zip(&model.input_signal[i0..i1])
                    .all(|(s, &signal)| model.output_offset[s.block] + s.port == signal);
            let delay = leaf.block.transport_delay();
            let same_delay = match model.delay_of[b] {
                Some(d) => delay.is_some_and(|t| {
                    t.delay == model.delays[d].delay && t.initial == model.delays[d].initial
                }),
                None => delay.is_none(),
            };
            let sample_time = model
                .discrete
                .iter()
                .find(|(db, _)| *db == b)
                .map(|(_, ts)| *ts);
            info.kind == leaf.kind
                && info.path == leaf.path
                && info.ports == leaf.ports
                && wires
                && same_delay
                && leaf.block.sample_time() == sample_time
        });
    if !same {
        return Ok(Some(diagram));
    }
    let options = SimOptions::from_spec(&diagram.simulation, &diagram.scope, &|option| {
        diagram.options_at.of(option)
    })?;
    for leaf in &diagram.blocks {
        check_switching_times(leaf, &options)?;
    }
    model.options = options;
    model.scope = diagram.scope;
    model.blocks = diagram.blocks.into_iter().map(|leaf| leaf.block).collect();
    Ok(None)
}

/// Switching times closer than the run's time resolution cannot be landed on one by one (the
/// run asks for them lazily; a periodic source shows it in its first two).
fn check_switching_times(leaf: &load::LeafBlock, options: &SimOptions) -> Result<()> {
    let in_run = |t: &f64| *t <= options.stop;
    if let Some(first) = leaf.block.next_breakpoint(options.start).filter(in_run) {
        if let Some(second) = leaf.block.next_breakpoint(first).filter(in_run) {
            let resolution = 1e-12 * options.stop.abs().max(options.start.abs()).max(1.0);
            if second - first < resolution {
                return Err(Error::Block {
                    at: leaf.at.clone(),
                    block: leaf.path.clone(),
                    param: None,
                    message: format!(
                        "switching times {first:?} and {second:?} are closer than the time resolution of this run ({resolution:e}): its period is too small for the horizon"
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Compile a loaded diagram: evaluate and check its options, lay its blocks out in flat
/// arrays, refuse an algebraic loop (naming the blocks on one cycle), order the blocks for
/// outputs and for sample hits, check every transport delay and sample time against the
/// run's time resolution, and find which delays each block's jumps reach.
pub fn compile(diagram: Diagram) -> Result<Model> {
    let options = SimOptions::from_spec(&diagram.simulation, &diagram.scope, &|option| {
        diagram.options_at.of(option)
    })?;
    let nb = diagram.blocks.len();

    let mut state_offset = Vec::with_capacity(nb + 1);
    let mut output_offset = Vec::with_capacity(nb + 1);
    let mut input_offset = Vec::with_capacity(nb + 1);
    let mut zc_offset = Vec::with_capacity(nb + 1);
    let (mut ns, mut no, mut ni, mut nz) = (0, 0, 0, 0);
    for leaf in &diagram.blocks {
        state_offset.push(ns);
        output_offset.push(no);
        input_offset.push(ni);
        zc_offset.push(nz);
        let p = &leaf.ports;
        ns += p.states;
        no += p.outputs.len();
        ni += p.inputs.len();
        nz += p.zero_crossings;
    }
    state_offset.push(ns);
    output_offset.push(no);
    input_offset.push(ni);
    zc_offset.push(nz);
    let signal_of = |s: SignalRef| output_offset[s.block] + s.port;
    let mut input_signal = Vec::with_capacity(ni);
    for leaf in &diagram.blocks {
        input_signal.extend(leaf.inputs.iter().map(|&s| signal_of(s)));
    }
    let mut signal_owner = Vec::with_capacity(no);
    for (b, leaf) in diagram.blocks.iter().enumerate() {
        signal_owner.extend((0..leaf.ports.outputs.len()).map(|p| (b, p)));
    }

    // The direct-feedthrough graph: an edge source -> consumer when the consumer reads that
    // input in its output function.
    // (`update_edge` would look through the source's edges for each wire: quadratic for a
    // block feeding many; a block's own sources are deduplicated instead.)
    let mut graph: DiGraph<usize, ()> = DiGraph::with_capacity(nb, ni);
    let nodes: Vec<NodeIndex> = (0..nb).map(|b| graph.add_node(b)).collect();
    let mut sources = Vec::new();
    for (b, leaf) in diagram.blocks.iter().enumerate() {
        sources.clear();
        sources.extend(
            leaf.inputs
                .iter()
                .enumerate()
                .filter(|&(i, _)| leaf.ports.feedthrough.get(i).copied().unwrap_or(true))
                .map(|(_, s)| s.block),
        );
        sources.sort_unstable();
        sources.dedup();
        for &source in &sources {
            graph.add_edge(nodes[source], nodes[b], ());
        }
    }
    let mut in_scc = vec![false; nb];
    for scc in petgraph::algo::kosaraju_scc(&graph) {
        let looped = scc.len() > 1 || graph.contains_edge(scc[0], scc[0]);
        if looped {
            let cycle = find_cycle(&graph, &scc, &mut in_scc);
            let names: Vec<String> = cycle
                .iter()
                .map(|&n| diagram.blocks[graph[n]].path.clone())
                .collect();
            let first = &diagram.blocks[graph[cycle[0]]];
            return Err(Error::AlgebraicLoop {
                at: first.at.clone(),
                blocks: names,
            });
        }
    }
    let order: Vec<usize> = petgraph::algo::toposort(&graph, None)
        .map_err(|c| Error::AlgebraicLoop {
            at: diagram.blocks[graph[c.node_id()]].at.clone(),
            blocks: vec![diagram.blocks[graph[c.node_id()]].path.clone()],
        })?
        .into_iter()
        .map(|n| graph[n])
        .collect();

    // Delays and sample times.
    let mut delays = Vec::new();
    let mut delay_of = vec![None; nb];
    let mut discrete = Vec::new();
    for (b, leaf) in diagram.blocks.iter().enumerate() {
        let variable = leaf.block.variable_transport_delay();
        if let Some(d) = leaf.block.transport_delay().or(variable) {
            if !(d.delay >= 0.0 && d.delay.is_finite()) {
                return Err(Error::Block {
                    at: leaf.at.clone(),
                    block: leaf.path.clone(),
                    param: Some("delay".into()),
                    message: format!("the delay must be >= 0 and finite, got {}", d.delay),
                });
            }
            let resolution = 1e-12 * options.stop.abs().max(options.start.abs()).max(1.0);
            if d.delay > 0.0 && d.delay < resolution {
                return Err(Error::Block {
                    at: leaf.at.clone(),
                    block: leaf.path.clone(),
                    param: Some("delay".into()),
                    message: format!(
                        "the delay {:e} is below the time resolution of this run ({resolution:e}): every step would have to be shorter; use 0 (a wire) or a larger delay",
                        d.delay
                    ),
                });
            }
            delay_of[b] = Some(delays.len());
            delays.push(DelayInfo {
                block: b,
                delay: d.delay,
                initial: d.initial,
                input: input_signal[input_offset[b]],
                lag_input: variable.map(|_| input_signal[input_offset[b] + 1]),
            });
        }
        if let Some(ts) = leaf.block.sample_time() {
            if !(ts.period > 0.0
                && ts.period.is_finite()
                && ts.offset >= 0.0
                && ts.offset.is_finite())
            {
                return Err(Error::Block {
                    at: leaf.at.clone(),
                    block: leaf.path.clone(),
                    param: Some("sample_time".into()),
                    message: format!(
                        "the sample time must be > 0 and finite, got {} (offset {})",
                        ts.period, ts.offset
                    ),
                });
            }
            let resolution = 1e-12 * options.stop.abs().max(options.start.abs()).max(1.0);
            if ts.period < resolution {
                return Err(Error::Block {
                    at: leaf.at.clone(),
                    block: leaf.path.clone(),
                    param: Some("sample_time".into()),
                    message: format!(
                        "the sample time {:e} is below the time resolution of this run ({resolution:e})",
                        ts.period
                    ),
                });
            }
            discrete.push((b, ts));
        }
        check_switching_times(leaf, &options)?;
    }

    let sample_order = sample_order(&diagram.blocks, &order, &discrete);

    // Which delays each block's output reaches, stopping at delays.
    // Blocks are visited in index order, so a repeated consumer is always the last one pushed
    // (`contains` over a block feeding 10^5 others was quadratic).
    let mut consumers: Vec<Vec<usize>> = vec![Vec::new(); nb];
    for (b, leaf) in diagram.blocks.iter().enumerate() {
        for s in &leaf.inputs {
            if consumers[s.block].last() != Some(&b) {
                consumers[s.block].push(b);
            }
        }
    }
    let positive_delay = |b: usize| delay_of[b].filter(|&d| delays[d].delay > 0.0);
    let downstream = downstream_delays(&consumers, &positive_delay);
    // The same through direct-feedthrough inputs only (a positive delay's own input counts: it
    // is where the path ends). A jump reaches these delays as a jump; every other delay in
    // `downstream_delays` it reaches through a block without direct feedthrough, which
    // integrates at least once, so as a corner or smoother.
    let mut sharp_consumers: Vec<Vec<usize>> = vec![Vec::new(); nb];
    for (b, leaf) in diagram.blocks.iter().enumerate() {
        for (i, s) in leaf.inputs.iter().enumerate() {
            let through = positive_delay(b).is_some()
                || leaf.ports.feedthrough.get(i).copied().unwrap_or(true);
            if through && !sharp_consumers[s.block].contains(&b) {
                sharp_consumers[s.block].push(b);
            }
        }
    }
    let sharp_downstream = downstream_delays(&sharp_consumers, &positive_delay);

    let stateful = order
        .iter()
        .copied()
        .filter(|&b| diagram.blocks[b].ports.states > 0)
        .collect();
    let with_zc = order
        .iter()
        .copied()
        .filter(|&b| diagram.blocks[b].ports.zero_crossings > 0)
        .collect();

    let record = diagram
        .record
        .iter()
        .map(|(name, s)| (name.clone(), signal_of(*s)))
        .collect();
    let signal_names = diagram
        .signals
        .iter()
        .map(|(name, s)| (name.clone(), signal_of(*s)))
        .collect();

    let mut blocks = Vec::with_capacity(nb);
    let mut info = Vec::with_capacity(nb);
    for leaf in diagram.blocks {
        info.push(BlockInfo {
            path: leaf.path,
            kind: leaf.kind,
            ports: leaf.ports,
            at: leaf.at,
        });
        blocks.push(leaf.block);
    }

    Ok(Model {
        name: diagram.name,
        file: diagram.file,
        files: diagram.files,
        scope: diagram.scope,
        options,
        blocks,
        info,
        state_offset,
        output_offset,
        input_offset,
        input_signal,
        zc_offset,
        order,
        stateful,
        with_zc,
        delays,
        delay_of,
        discrete,
        sample_order,
        downstream_delays: downstream,
        sharp_downstream_delays: sharp_downstream,
        record,
        signal_names,
        signal_owner,
        plot: diagram.plot,
    })
}

/// The order blocks take a sample hit in: Simulink's "outputs of every block in execution
/// order, then the updates", where a discrete block's [`Block::update_discrete`] is its output
/// at the hit. A topological order (Kahn's) of the direct-feedthrough edges plus every input
/// edge of a discrete block, so a zero-order hold behind another samples the other's new
/// value, not the one it held before. Among blocks ready together: the shorter sample period
/// first (Simulink's rate order; continuous blocks count as period 0), then the execution
/// order. A discrete block in a loop with blocks of direct feedthrough only (a hold feeding
/// back to itself through a gain) closes a cycle of these edges; the feedthrough edges alone
/// have none (compile refused the algebraic loop), so a remaining block whose feedthrough
/// inputs are all done exists, and it is a discrete block: the one first in the same priority
/// goes next, reading the values its loop had before the hit (a unit delay around the loop,
/// as a hold there always was). Time O(n log n) in the blocks and wires.
fn sample_order(
    blocks: &[load::LeafBlock],
    order: &[usize],
    discrete: &[(usize, SampleTime)],
) -> Vec<(usize, u32)> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let nb = blocks.len();
    let mut discrete_of = vec![u32::MAX; nb];
    let mut period = vec![0u64; nb];
    for (k, (b, ts)) in discrete.iter().enumerate() {
        discrete_of[*b] = k as u32;
        // Positive finite floats order as their bit patterns.
        period[*b] = ts.period.to_bits();
    }
    let mut position = vec![0usize; nb];
    for (i, &b) in order.iter().enumerate() {
        position[b] = i;
    }
    // Edges source -> consumer: (consumer, through feedthrough?).
    let mut consumers: Vec<Vec<(usize, bool)>> = vec![Vec::new(); nb];
    let mut waiting_all = vec![0usize; nb];
    let mut waiting_feedthrough = vec![0usize; nb];
    for (b, leaf) in blocks.iter().enumerate() {
        let sampled = discrete_of[b] != u32::MAX;
        for (i, s) in leaf.inputs.iter().enumerate() {
            let feedthrough = leaf.ports.feedthrough.get(i).copied().unwrap_or(true);
            if feedthrough || sampled {
                consumers[s.block].push((b, feedthrough));
                waiting_all[b] += 1;
                waiting_feedthrough[b] += usize::from(feedthrough);
            }
        }
    }
    let key = |b: usize| Reverse((period[b], position[b], b));
    let mut ready = BinaryHeap::with_capacity(nb);
    // Blocks whose feedthrough inputs are all done (candidates to break a cycle).
    let mut fallback = BinaryHeap::new();
    for b in 0..nb {
        if waiting_all[b] == 0 {
            ready.push(key(b));
        } else if waiting_feedthrough[b] == 0 {
            fallback.push(key(b));
        }
    }
    let mut done = vec![false; nb];
    let mut result = Vec::with_capacity(nb);
    while result.len() < nb {
        let next = match ready.pop() {
            Some(Reverse((_, _, b))) => b,
            None => match fallback.pop() {
                Some(Reverse((_, _, b))) => b,
                // Not reached (the feedthrough graph is acyclic); the rest follow below.
                None => break,
            },
        };
        if std::mem::replace(&mut done[next], true) {
            continue;
        }
        result.push((next, discrete_of[next]));
        for &(c, feedthrough) in &consumers[next] {
            if done[c] {
                continue;
            }
            waiting_all[c] -= 1;
            if feedthrough {
                waiting_feedthrough[c] -= 1;
            }
            if waiting_all[c] == 0 {
                ready.push(key(c));
            } else if feedthrough && waiting_feedthrough[c] == 0 {
                fallback.push(key(c));
            }
        }
    }
    for &b in order {
        if !done[b] {
            result.push((b, discrete_of[b]));
        }
    }
    result
}

/// One cycle through the nodes of a strongly connected component, in edge order. `in_scc` is
/// all false on entry and on return (a membership mask: `scc.contains` was quadratic).
fn find_cycle(
    graph: &DiGraph<usize, ()>,
    scc: &[NodeIndex],
    in_scc: &mut [bool],
) -> Vec<NodeIndex> {
    let start = *scc.iter().min_by_key(|n| graph[**n]).unwrap_or(&scc[0]);
    if graph.contains_edge(start, start) {
        return vec![start];
    }
    for n in scc {
        in_scc[n.index()] = true;
    }
    let path = shortest_cycle(graph, start, in_scc);
    for n in scc {
        in_scc[n.index()] = false;
    }
    path.unwrap_or_else(|| scc.to_vec())
}

fn shortest_cycle(
    graph: &DiGraph<usize, ()>,
    start: NodeIndex,
    in_scc: &[bool],
) -> Option<Vec<NodeIndex>> {
    // Breadth-first search inside the component for the shortest way back to `start`.
    let mut parent: HashMap<NodeIndex, NodeIndex> = HashMap::new();
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some(n) = queue.pop_front() {
        for m in graph.neighbors(n) {
            if !in_scc[m.index()] {
                continue;
            }
            if m == start {
                let mut path = vec![n];
                let mut cur = n;
                while cur != start {
                    cur = parent[&cur];
                    path.push(cur);
                }
                path.reverse();
                return Some(path);
            }
            if let std::collections::hash_map::Entry::Vacant(e) = parent.entry(m) {
                e.insert(n);
                queue.push_back(m);
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::downstream_delays;

    /// The definition: a traversal from each block's consumers that stops at positive delays.
    fn by_traversal(
        consumers: &[Vec<usize>],
        delay: &dyn Fn(usize) -> Option<usize>,
    ) -> Vec<Vec<usize>> {
        let nb = consumers.len();
        (0..nb)
            .map(|start| {
                let mut seen = vec![false; nb];
                let mut stack = consumers[start].clone();
                let mut found = Vec::new();
                while let Some(b) = stack.pop() {
                    if std::mem::replace(&mut seen[b], true) {
                        continue;
                    }
                    if let Some(d) = delay(b) {
                        found.push(d);
                        continue;
                    }
                    stack.extend(consumers[b].iter().copied());
                }
                found.sort_unstable();
                found.dedup();
                found
            })
            .collect()
    }

    #[test]
    fn downstream_delays_match_the_traversal_on_random_wirings() {
        // Random wirings with loops, self-loops, delays in loops and chains of delays.
        let mut seed: u64 = 0x2545_F491_4F6C_DD1D;
        let mut next = |m: usize| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % m as u64) as usize
        };
        for case in 0..300 {
            let nb = 1 + next(40);
            let is_delay: Vec<bool> = (0..nb).map(|_| next(4) == 0).collect();
            let index: Vec<usize> = is_delay
                .iter()
                .scan(0, |k, &d| {
                    *k += d as usize;
                    Some(*k - 1)
                })
                .collect();
            let delay = |b: usize| is_delay[b].then(|| index[b]);
            let consumers: Vec<Vec<usize>> = (0..nb)
                .map(|_| {
                    let mut cs: Vec<usize> = (0..next(4)).map(|_| next(nb)).collect();
                    cs.sort_unstable();
                    cs.dedup();
                    cs
                })
                .collect();
            assert_eq!(
                downstream_delays(&consumers, &delay),
                by_traversal(&consumers, &delay),
                "case {case}: {consumers:?}, delays at {is_delay:?}"
            );
        }
    }
}
