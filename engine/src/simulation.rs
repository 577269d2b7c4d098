//! A simulation a host owns: a compiled diagram it can run, read, change and run again.
//!
//! The block types come from the registry the host gives (the `blocksim` crate's
//! `registry()` has every shipped one; its crate documentation shows a whole run).
//!
//! Every run starts from the blocks as built ([`crate::block::Block::reset`]), so two runs of
//! one `Simulation` give the same numbers bit for bit, noise included.

#![warn(missing_docs)]

use std::path::{Path, PathBuf};

use crate::compile::options::{OptionOverrides, SimOptions};
use crate::compile::{self, Model, STRING_DIAGRAM};
use crate::error::Result;
use crate::linear::{self, Linearization};
use crate::load;
use crate::load::registry::Registry;
use crate::load::source::{DiagramSource, MemorySource};
use crate::run::record::MemoryRecorder;
use crate::run::sim::{self, RunHook, RunStats};

/// A compiled diagram, the source it was read from, its parameter overrides and the rows of
/// its last run.
pub struct Simulation {
    source: Box<dyn DiagramSource + Send>,
    path: PathBuf,
    registry: Registry,
    overrides: Vec<(String, String)>,
    model: Model,
    recording: MemoryRecorder,
    stats: RunStats,
    /// Every signal at the end of the last run (right side), in signal order.
    last_signals: Vec<f64>,
    recompiles: usize,
}

impl Simulation {
    /// Compile a diagram given as text (it is called `diagram.yaml` in messages; it can include
    /// no subsystem file: see [`Simulation::from_source`]).
    pub fn from_str(yaml: &str, registry: &Registry) -> Result<Simulation> {
        let source = MemorySource::new().with(STRING_DIAGRAM, yaml);
        Simulation::from_source(source, STRING_DIAGRAM, registry)
    }

    /// Compile the diagram at `path` of `source` (a [`crate::load::source::FileSystem`] with a search
    /// path, a [`MemorySource`] holding it and its subsystem files, ...).
    pub fn from_source(
        source: impl DiagramSource + Send + 'static,
        path: impl AsRef<Path>,
        registry: &Registry,
    ) -> Result<Simulation> {
        Simulation::from_source_with(source, path, &[], registry)
    }

    /// [`Simulation::from_source`] with parameter overrides `(name, expression)` applied as
    /// the command line's `--set name=expression` applies them: before the first compile, so
    /// a diagram that compiles only with them (or fails only with them) is reported as such.
    pub fn from_source_with(
        source: impl DiagramSource + Send + 'static,
        path: impl AsRef<Path>,
        overrides: &[(String, String)],
        registry: &Registry,
    ) -> Result<Simulation> {
        let path = path.as_ref().to_path_buf();
        let model = compile::compile_from(&source, &path, overrides, registry, &|_| {})?;
        Ok(Simulation {
            source: Box::new(source),
            path,
            registry: registry.clone(),
            overrides: overrides.to_vec(),
            model,
            recording: MemoryRecorder::new(),
            stats: RunStats::default(),
            last_signals: Vec::new(),
            recompiles: 0,
        })
    }

    /// Run from the start to the diagram's `stop`, keeping the recorded rows.
    pub fn run(&mut self) -> Result<&MemoryRecorder> {
        self.run_with(&OptionOverrides::default(), None)
    }

    /// Run from the start to `t` (instead of `stop`), keeping the recorded rows. Each run
    /// starts again from the start time with every block as built: a run is not resumed.
    pub fn run_until(&mut self, t: f64) -> Result<&MemoryRecorder> {
        let until = OptionOverrides {
            stop: Some(t),
            ..Default::default()
        };
        self.run_with(&until, None)
    }

    /// Run with the diagram's options changed by `overrides` for this run only (what the
    /// command line's `--stop`, `--rtol`, `--solver`, ... change; checked as a whole by
    /// [`SimOptions::with_overrides`]), calling `hook` after every accepted step and at every
    /// sample hit: a host's way to stop a long run (an error from the hook ends it as
    /// [`crate::Error::Stopped`]). The hook observes only: the rows are the same bit for bit
    /// with or without one.
    pub fn run_with(
        &mut self,
        overrides: &OptionOverrides,
        hook: Option<&mut dyn RunHook>,
    ) -> Result<&MemoryRecorder> {
        self.recording = MemoryRecorder::new();
        self.last_signals.clear();
        let (stats, end) =
            sim::simulate_recording(&mut self.model, overrides, &mut self.recording, hook)?;
        self.stats = stats;
        self.last_signals = end.signals;
        Ok(&self.recording)
    }

    /// The diagram's top-level parameters and their values, in definition order.
    pub fn parameters(&self) -> Vec<(String, f64)> {
        self.model
            .parameters()
            .map(|(name, value)| (name.to_string(), value))
            .collect()
    }

    /// The names of `record:`, in column order.
    pub fn recorded_names(&self) -> Vec<String> {
        self.model.recorded().map(str::to_string).collect()
    }

    /// The diagram's run options (its `simulation:` section, evaluated; valid).
    pub fn options(&self) -> &SimOptions {
        self.model.options()
    }

    /// The diagram linearized at its initial state (`at: None`) or at the state a run reaches
    /// at `at`, as `blocksim linearize` and `blocksim freq` linearize it: from a fresh compile
    /// of the same file and overrides, so this simulation's blocks are left as they are (an
    /// analysis takes hardware blocks offline for good).
    pub fn linearize(&self, at: Option<f64>) -> linear::Result<Linearization> {
        let mut model = compile::compile_from(
            self.source.as_ref(),
            &self.path,
            &self.overrides,
            &self.registry,
            &|_| {},
        )?;
        let op = match at {
            None => linear::initial_operating_point(&mut model),
            Some(t) => linear::operating_point_at(&mut model, t),
        }?;
        Linearization::new(&model, &op)
    }

    /// Forget the last run's rows and values, and put every block back as built.
    pub fn reset(&mut self) {
        self.recording = MemoryRecorder::new();
        self.stats = RunStats::default();
        self.last_signals.clear();
        for block in &mut self.model.blocks {
            block.reset();
        }
    }

    /// The rows of the last run (empty before the first).
    pub fn recording(&self) -> &MemoryRecorder {
        &self.recording
    }

    /// A recorded column of the last run, by the name in `record:`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.recording.column(name)
    }

    /// The value of any signal (`blk`, `blk.port`, `sub/inner`, ...) where the last run ended.
    pub fn value(&self, name: &str) -> Option<f64> {
        let s = self.model.signal(name)?;
        self.last_signals.get(s).copied()
    }

    /// Counters of the last run.
    pub fn stats(&self) -> &RunStats {
        &self.stats
    }

    /// Set a top-level parameter (as `--set name=value` does) and rebuild the blocks. When the
    /// diagram's structure is unchanged (the same blocks, wires, delays and sample times: a
    /// gain, a setpoint, a seed changed) the new blocks go into the compiled model as it is;
    /// otherwise it is compiled again. On an error the simulation keeps its previous values.
    pub fn set_parameter(&mut self, name: &str, value: f64) -> Result<()> {
        let mut overrides = self.overrides.clone();
        let text = if value.is_finite() {
            format!("{value:?}")
        } else {
            format!("{value}")
        };
        match overrides.iter_mut().find(|(n, _)| n == name) {
            Some(entry) => entry.1 = text,
            None => overrides.push((name.to_string(), text)),
        }
        let diagram = load::load_from(
            self.source.as_ref(),
            &self.path,
            &overrides,
            &self.registry,
            &|_| {},
        )?;
        if let Some(diagram) = compile::replace_blocks(&mut self.model, diagram)? {
            self.model = compile::compile(diagram)?;
            self.recompiles += 1;
        }
        self.overrides = overrides;
        self.reset();
        Ok(())
    }

    /// How many times [`Simulation::set_parameter`] had to compile the diagram again (the
    /// structure changed).
    pub fn recompiles(&self) -> usize {
        self.recompiles
    }

    /// The `range: [lo, hi]` of each top-level parameter written in the long form
    /// `NAME: {value: EXPR, range: [lo, hi]}` (docs/view.md), read from the top file as it is
    /// now; a file that no longer reads gives none.
    pub fn declared_ranges(&self) -> Vec<(String, [f64; 2])> {
        let Ok(text) = self.source.read(&self.path) else {
            return Vec::new();
        };
        let Ok(spec) = crate::load::yaml::parse_diagram(&text) else {
            return Vec::new();
        };
        spec.params
            .iter()
            .filter_map(|(name, value)| {
                let range = crate::load::params::declared_range(name, value).ok()??;
                Some((name.clone(), range))
            })
            .collect()
    }

    /// Every file the diagram was read from (the top file first, then its subsystem files):
    /// what a host watches for changes.
    pub fn files(&self) -> &[PathBuf] {
        self.model.files()
    }

    /// The diagram's `plot:` section, if it has one.
    pub fn plot(&self) -> Option<&crate::load::spec::PlotSpec> {
        self.model.plot()
    }

    /// Tell every block that no run or analysis of this simulation may talk to the outside
    /// world (a hardware block serves its model in-process) until the blocks are built again
    /// ([`Simulation::set_parameter`] builds them again: call this after it too).
    pub fn offline(&mut self) {
        crate::linear::offline(&mut self.model);
    }

    /// The compiled model (its name, blocks, signals, options), read-only.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The compiled model, to change its options for every later run (through the checks of
    /// [`Model::set_options`] and [`Model::apply_overrides`]; one run's changes go to
    /// [`Simulation::run_with`]). [`Simulation::set_parameter`] reads the file's options
    /// again.
    pub fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }
}
