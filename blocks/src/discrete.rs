//! Discrete blocks: `zero_order_hold`.
//!
//! (`uniform_noise`, also discrete, lives with the sources.)

use blocksim_engine::block::{Block, BlockError, Ports, SampleTime};
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::util::positive;

/// Register the discrete blocks, in listing order.
pub fn register(registry: &mut Registry) {
    registry.register(ZERO_ORDER_HOLD);
}

pub static ZERO_ORDER_HOLD: BlockType = BlockType {
    name: "zero_order_hold",
    summary: "Zero-order hold: samples u at start + k sample_time and holds it (no direct feedthrough: breaks algebraic loops).",
    inputs: "u",
    outputs: "y",
    params: &[ParamDoc {
        name: "sample_time",
        kind: ParamKind::Number,
        default: None,
        doc: "Time between samples, > 0; the first sample is at the start.",
    }],
    build: build_zero_order_hold,
};

/// A zero-order hold.
///
/// The engine calls [`Block::update_discrete`] at each hit with the input at the hit (after
/// every block upstream, another hold included, has taken its own hit: Simulink's order) and
/// then recomputes the outputs, so the output changes at the hit itself although `output` reads only
/// the held value. That is why the input has no direct feedthrough (a ZOH in a loop breaks the
/// algebraic loop). The held value before the first hit is 0. There is no continuous linear
/// model (`linear_model` is `None`).
#[derive(Clone, Debug)]
pub struct ZeroOrderHold {
    pub sample_time: f64,
    held: f64,
}

impl ZeroOrderHold {
    /// Checks `sample_time > 0` and finite.
    pub fn new(sample_time: f64) -> Result<ZeroOrderHold, BuildError> {
        positive("sample_time", sample_time)?;
        Ok(ZeroOrderHold {
            sample_time,
            held: 0.0,
        })
    }

    /// The value held now.
    pub fn held(&self) -> f64 {
        self.held
    }
}

fn build_zero_order_hold(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(ZeroOrderHold::new(args.number("sample_time")?)?))
}

impl Block for ZeroOrderHold {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_feedthrough(false)
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = self.held;
    }
    fn sample_time(&self) -> Option<SampleTime> {
        Some(SampleTime {
            period: self.sample_time,
            offset: 0.0,
        })
    }
    fn update_discrete(&mut self, _t: f64, _x: &[f64], u: &[f64]) -> Result<(), BlockError> {
        self.held = u[0];
        Ok(())
    }
    fn reset(&mut self) {
        self.held = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_the_sample() {
        let mut h = ZeroOrderHold::new(0.5).unwrap();
        assert_eq!(h.ports().feedthrough, vec![false]);
        let mut y = [f64::NAN];
        h.output(0.0, &[], &[7.0], &mut y);
        assert_eq!(y[0], 0.0);
        h.update_discrete(0.0, &[], &[3.0]).unwrap();
        h.output(0.2, &[], &[9.0], &mut y);
        assert_eq!(y[0], 3.0);
        assert_eq!(h.sample_time().unwrap().period, 0.5);
        assert!(ZeroOrderHold::new(0.0).is_err());
        assert!(ZeroOrderHold::new(f64::INFINITY).is_err());
    }
}
