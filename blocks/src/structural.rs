//! Structural markers for subsystems: `inport`, `outport`.
//!
//! The engine's loader resolves a subsystem's `inport` and `outport` blocks into wires and never
//! instantiates them; they are registered so that `blocksim blocks` documents them and their
//! fields are validated like any other block's. (`subsystem` itself is registered by the
//! engine's loader, not here.) Built on their own they are harmless: an `inport` outputs 0, an
//! `outport` swallows its input.

use blocksim_engine::block::{Block, LinearModel, Ports};
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::util::{integer, static_model};

/// Register the structural markers, in listing order.
pub(crate) fn register(registry: &mut Registry) {
    registry.register(INPORT);
    registry.register(OUTPORT);
}

pub(crate) static INPORT: BlockType = BlockType {
    name: "inport",
    summary:
        "Subsystem input: inside a subsystem file, the signal the parent connects to this port.",
    inputs: "none",
    outputs: "y",
    params: &[ParamDoc {
        name: "port",
        kind: ParamKind::Number,
        default: Some("file order"),
        doc: "Port number, an integer >= 1; by default the inports are numbered in file order.",
    }],
    build: build_inport,
};

pub(crate) static OUTPORT: BlockType = BlockType {
    name: "outport",
    summary:
        "Subsystem output: inside a subsystem file, the signal the subsystem exposes on this port.",
    inputs: "u",
    outputs: "none",
    params: &[ParamDoc {
        name: "port",
        kind: ParamKind::Number,
        default: Some("file order"),
        doc: "Port number, an integer >= 1; by default the outports are numbered in file order.",
    }],
    build: build_outport,
};

/// The port number, if given.
fn port(args: &BlockArgs) -> Result<Option<u64>, BuildError> {
    args.opt_number("port")?
        .map(|v| integer("port", v, 1, 1_000_000))
        .transpose()
}

/// An `inport` built on its own: outputs 0. Its `port` number is only checked here: the
/// loader reads it from the file when it resolves the subsystem's ports.
#[derive(Clone, Debug)]
pub(crate) struct Inport;

/// An `outport` built on its own: no outputs. Its `port` number is checked, as an `inport`'s.
#[derive(Clone, Debug)]
pub(crate) struct Outport;

fn build_inport(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    port(args)?;
    Ok(Box::new(Inport))
}

fn build_outport(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    port(args)?;
    Ok(Box::new(Outport))
}

impl Block for Inport {
    fn ports(&self) -> Ports {
        Ports::new(&[], &["y"])
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = 0.0;
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(static_model(Vec::new(), None))
    }
}

impl Block for Outport {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &[]).with_feedthrough(false)
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(static_model(Vec::new(), None))
    }
}
