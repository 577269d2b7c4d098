//! The two TOM1A blocks: `tom1a_model` (the physics model, offline, no protocol) and `tom1a`
//! (the rig behind a backend: the virtual one over the real protocol path, a serial port, or
//! TCP), and their registration. The files: `model_block.rs` (`tom1a_model`), `tom1a.rs` (the
//! block: sampling, clamping, plausibility, the safe state), `session.rs` (the link and the
//! dialect's exchange, which `rig probe` also uses), `registration.rs` (parameters, builders,
//! docs); the run log is `crate::runlog`.
//!
//! # Linear analysis
//!
//! Both blocks are sampled (inputs held between hits, readings sampled), but what they stand
//! for is a continuous plant: their linear model is that of the physics of `model.rs`
//! ([`ModelParams::jacobian`]) at the model's state, with the dead time as an internal delay
//! of the block ([`InternalDelay`]) and the clamping of the commands as the slope of the mode it
//! is in. The sample-and-hold is linearized as a unit gain (as Simulink linearizes a
//! zero-order hold into a continuous model): it adds about half a sample period of effective
//! lag that the linear model does not show. For `tom1a` the model is the one the block is
//! configured with (the `sim` backend's rig), whatever its backend: the hardware cannot be
//! asked for its linearization. An analysis puts the block [`Block::offline`](blocksim_engine::Block::offline) first, so a run to
//! the operating point (`--at T`) serves that model in-process and never opens the serial port
//! or the TCP connection, nor writes the run log; the mode says which backend was not opened.

use blocksim_engine::block::{InternalDelay, LinearModel, ModelState, Ports};

use crate::model::{ModelParams, PhysicsState, STATE_NAMES};
use crate::udaq;

mod model_block;
mod registration;
pub(crate) mod session;
mod tom1a;

pub use model_block::Tom1aModelBlock;
pub use registration::{register, TOM1A, TOM1A_MODEL};
pub use tom1a::{Tom1aBlock, Tom1aConfig, DEFAULT_MAX_OUT_OF_SYNC, MAX_HELD_IN_A_ROW};

pub(crate) const INPUTS: [&str; 3] = ["bulb", "fan", "led"];
/// The outputs of every dialect: the first three of [`udaq::READINGS`]; the `udaq28lt`
/// dialect has all six.
const OUTPUTS: [&str; 3] = ["temperature", "light", "fan_speed"];

pub(crate) fn ports() -> Ports {
    Ports::new(&INPUTS, &OUTPUTS).with_feedthrough(false)
}

pub(crate) fn udaq_ports() -> Ports {
    Ports::new(&INPUTS, &udaq::READINGS).with_feedthrough(false)
}

/// The virtual rig's fan current per percent of fan command, in the unit of the `fan_current`
/// calibration (the physics model has no current; a fan's current follows its drive).
pub const FAN_CURRENT_PER_PERCENT: f64 = 0.4;

pub(crate) fn check_inputs(t: f64, u: &[f64]) -> Result<[f64; 3], String> {
    let mut v = [0.0; 3];
    for (i, name) in INPUTS.iter().enumerate() {
        let x = u.get(i).copied().unwrap_or(0.0);
        if !x.is_finite() {
            return Err(format!("the `{name}` input is {x} at t = {t} s"));
        }
        v[i] = x;
    }
    Ok(v)
}

/// The slope of `clamp(clamp(v, lo, hi), 0, 100)` (the block's limits, then the model's
/// drivers) at `v`, and the name of its mode. The limits themselves count as inside, as for the
/// saturation block. A non-finite input has slope NaN: the analysis then reports it.
fn clamp_mode(v: f64, (lo, hi): (f64, f64)) -> (f64, &'static str) {
    if !v.is_finite() {
        return (f64::NAN, "not finite");
    }
    let c = v.clamp(lo, hi);
    if v > hi || c > 100.0 {
        (0.0, "at upper limit")
    } else if v < lo || c < 0.0 {
        (0.0, "at lower limit")
    } else {
        (1.0, "linear")
    }
}

/// The linear model of a TOM1A block (the module doc, "Linear analysis"): the physics `p`
/// linearized at `x`, the commands `u` clamped to `limits` and then to `[0, 100]`. Extra
/// states `theta1, theta2, fan_rpm, light`; internal delay `bulb_applied -> bulb_delayed`.
/// `source` opens the mode text (which model, at which state).
pub fn physics_linear_model(
    p: &ModelParams,
    x: &PhysicsState,
    u: &[f64],
    limits: (f64, f64),
    source: &str,
    udaq_outputs: bool,
) -> LinearModel {
    let jac = p.jacobian(x);
    let mut g = [0.0; 3];
    let mut modes = Vec::with_capacity(4);
    for (i, name) in INPUTS.iter().enumerate() {
        let (slope, mode) = clamp_mode(u.get(i).copied().unwrap_or(0.0), limits);
        g[i] = slope;
        modes.push(format!("{name} {mode}"));
    }
    if jac.c[1][3] == 0.0 {
        modes.push("light reading clamped".into());
    }
    // n = 4 states; m = 4 inputs [bulb, fan, led, z]; p = 4 outputs [temperature, light,
    // fan_speed, v], with v the applied bulb and z = v delayed. The udaq28lt dialect's
    // outputs come before v: its filtered channels as their raw ones (the rig's filter is
    // not modelled: unit gain, like the hold), its fan current proportional to the fan.
    let extra = if udaq_outputs { 3 } else { 0 };
    let (n, m, p_out) = (4, 4, 4 + extra);
    let mut b = vec![0.0; n * m];
    for i in 0..n {
        for j in 0..3 {
            b[i * m + j] = jac.b[i][j] * g[j];
        }
        b[i * m + 3] = jac.b_delayed[i];
    }
    let mut c = vec![0.0; p_out * n];
    for (r, row) in jac.c.iter().take(3).enumerate() {
        c[r * n..(r + 1) * n].copy_from_slice(row);
    }
    if udaq_outputs {
        for (r, from) in [(3, 0), (4, 1)] {
            c[r * n..(r + 1) * n].copy_from_slice(&jac.c[from]);
        }
    }
    let mut d = vec![0.0; p_out * m];
    d[(3 + extra) * m] = g[0];
    if udaq_outputs {
        d[5 * m + 1] = FAN_CURRENT_PER_PERCENT * g[1];
    }
    LinearModel {
        a: jac.a.iter().flatten().copied().collect(),
        b,
        c,
        d,
        mode: Some(format!("{source}; {}", modes.join(", "))),
        extra_states: STATE_NAMES
            .iter()
            .zip([x.theta1, x.theta2, x.rpm, x.light])
            .map(|(name, value)| ModelState {
                name: name.to_string(),
                value,
            })
            .collect(),
        delays: vec![InternalDelay {
            delay: jac.dead_time,
            input: "bulb_applied".into(),
            output: "bulb_delayed".into(),
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamp_modes_count_the_limits_as_inside() {
        let l = (0.0, 80.0);
        assert_eq!(clamp_mode(80.0, l), (1.0, "linear"));
        assert_eq!(clamp_mode(0.0, l), (1.0, "linear"));
        assert_eq!(clamp_mode(80.5, l), (0.0, "at upper limit"));
        assert_eq!(clamp_mode(-1.0, l), (0.0, "at lower limit"));
        // Wide limits: the model's own [0, 100] clamps.
        assert_eq!(clamp_mode(120.0, (-50.0, 150.0)), (0.0, "at upper limit"));
        assert_eq!(clamp_mode(-10.0, (-50.0, 150.0)), (0.0, "at lower limit"));
        let (slope, mode) = clamp_mode(f64::NAN, l);
        assert!(slope.is_nan() && mode == "not finite");
    }
}
