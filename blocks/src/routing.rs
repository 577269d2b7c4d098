//! Signal routing: `switch`, with Simulink's ports and criteria.
//!
//! The choice of input is a mode chosen in [`Block::update_mode`] and frozen within a step; the
//! zero-crossing function `ctrl - threshold` (or `ctrl` for `u2 != 0`) tells the engine when it
//! is wrong. When `ctrl` is exactly on the threshold at an event (typical at the start) the
//! engine would not see it leave, so the block marks a *tie* and applies the criterion to the
//! input itself until the next event (see [`crate::discontinuities`]).

use blocksim_engine::block::{Block, LinearModel, Ports};
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::util::static_model;

/// Register the routing blocks, in listing order.
pub(crate) fn register(registry: &mut Registry) {
    registry.register(SWITCH);
}

pub(crate) static SWITCH: BlockType = BlockType {
    name: "switch",
    summary: "Switch, as Simulink's: y = in1 when ctrl meets the criterion, else in2 (the change of choice is a located zero crossing).",
    inputs: "in1, ctrl, in2 (in this port order, as Simulink's u1, u2, u3)",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "criterion",
            kind: ParamKind::Text,
            default: Some("\"u2 >= threshold\""),
            doc: "When in1 passes: \"u2 >= threshold\", \"u2 > threshold\" or \"u2 != 0\" (Simulink's `u2 ~= 0`, also accepted).",
        },
        ParamDoc {
            name: "threshold",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "The threshold of the first two criteria, finite (not read by \"u2 != 0\").",
        },
    ],
    build: build_switch,
};

/// When `in1` passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Criterion {
    /// `ctrl >= threshold`
    AtLeast,
    /// `ctrl > threshold`
    Above,
    /// `ctrl != 0`
    NonZero,
}

/// `switch`; ports `in1, ctrl, in2`, `z = [ctrl - threshold]` (`[ctrl]` for `u2 != 0`).
#[derive(Clone, Debug)]
pub(crate) struct Switch {
    pub(crate) criterion: Criterion,
    pub(crate) threshold: f64,
    first: bool,
    /// `ctrl` was exactly on the threshold at the last event.
    tie: bool,
}

const IN1: usize = 0;
const CTRL: usize = 1;
const IN2: usize = 2;

impl Switch {
    pub(crate) fn new(criterion: Criterion, threshold: f64) -> Switch {
        let threshold = if criterion == Criterion::NonZero {
            0.0
        } else {
            threshold
        };
        Switch {
            criterion,
            threshold,
            first: false,
            tie: false,
        }
    }

    fn passes(&self, ctrl: f64) -> bool {
        match self.criterion {
            Criterion::AtLeast => ctrl >= self.threshold,
            Criterion::Above => ctrl > self.threshold,
            Criterion::NonZero => ctrl != 0.0,
        }
    }
}

fn build_switch(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let text = args.text("criterion")?.unwrap_or("u2 >= threshold");
    let normalized: String = text.split_whitespace().collect();
    let criterion = match normalized.as_str() {
        "u2>=threshold" => Criterion::AtLeast,
        "u2>threshold" => Criterion::Above,
        "u2!=0" | "u2~=0" => Criterion::NonZero,
        _ => {
            return Err(BuildError::param(
                "criterion",
                format!(
                    "`criterion` must be \"u2 >= threshold\", \"u2 > threshold\" or \"u2 != 0\", got \"{text}\""
                ),
            ))
        }
    };
    Ok(Box::new(Switch::new(
        criterion,
        args.finite_or("threshold", 0.0)?,
    )))
}

impl Block for Switch {
    fn ports(&self) -> Ports {
        Ports::new(&["in1", "ctrl", "in2"], &["y"]).with_zero_crossings(1)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        let first = if self.tie {
            self.passes(u[CTRL])
        } else {
            self.first
        };
        y[0] = if first { u[IN1] } else { u[IN2] };
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        z[0] = u[CTRL] - self.threshold;
    }
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        let first = self.passes(u[CTRL]);
        let tie = u[CTRL] == self.threshold;
        let changed = first != self.first || tie != self.tie;
        self.first = first;
        self.tie = tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let (d, mode) = if self.first {
            (vec![1.0, 0.0, 0.0], "in1 passes")
        } else {
            (vec![0.0, 0.0, 1.0], "in2 passes")
        };
        Some(static_model(d, Some(mode)))
    }
}
