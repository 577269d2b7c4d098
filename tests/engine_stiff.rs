//! The implicit solver `rodas4` on stiff diagrams, against closed forms and method-of-steps
//! solutions; the Jacobian it uses, against the matrices the diagrams spell out.

mod support;

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use blocksim_engine::block::{Block, LinearModel, Ports};
use blocksim_engine::compile::compile_str;
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError};
use blocksim_engine::run::delay::Side;
use blocksim_engine::run::jacobian::{with_forced_storage, JacobianSource, JacobianWork, Storage};
use blocksim_engine::run::record::MemoryRecorder;
use blocksim_engine::run::sim::{simulate, System};
use blocksim_engine::run::solver::{LinearAlgebra, Problem};
use support::lag_chain::lag_chain;
use support::{max_error, run};

/// The two-pole step `1/((s + 1)(ε s + 1))`, `ε = 1e-5`: with `y(0) = y'(0) = 0`, partial
/// fractions give `y = 1 - e^(-t)/(1 - ε) + ε e^(-t/ε)/(1 - ε)`.
fn two_pole_step(eps: f64, t: f64) -> f64 {
    if t < 0.0 {
        return 0.0;
    }
    1.0 - (-t).exp() / (1.0 - eps) + eps * (-t / eps).exp() / (1.0 - eps)
}

/// The stiff case: dopri5 needs 271 866 steps for it (its stability bound is
/// `h < 3.3 ε`); rodas4 must do it in under 500 and stay within 1e-8 of the closed form, at
/// its steps and on an output grid read from its dense output.
#[test]
fn two_pole_stiff_step_in_under_500_steps() {
    for solver in ["rodas4", "auto"] {
        two_pole_stiff_step_with(solver);
    }
}

fn two_pole_stiff_step_with(solver: &str) {
    let diagram = |grid: &str| {
        format!(
            "params: {{eps: 1e-5}}\nsimulation: {{stop: 10, solver: {solver}, rtol: 1e-8, atol: 1e-10{grid}}}\n\
             blocks:\n  w: {{type: step, time: 0}}\n  \
             y: {{type: transfer_fcn, tf: \"1/((s + 1)*(eps*s + 1))\", in: [w]}}\nrecord: [y]\n"
        )
    };
    let (rec, stats) = run(&diagram(""));
    let steps = stats.accepted_steps + stats.rejected_steps;
    assert!(steps < 500, "{solver}: {steps} steps: {stats:?}");
    // Two states: below the size where a sparse LU pays, the dense path.
    assert_eq!(
        stats.jacobian,
        Some(LinearAlgebra::Dense { n: 2 }),
        "{solver}"
    );
    let err = max_error(&rec, "y", 0.0, 10.0, |t| two_pole_step(1e-5, t));
    assert!(err < 1e-8, "{solver}: max error {err} at the steps");
    let (rec, _) = run(&diagram(", output_step: 0.001"));
    assert_eq!(rec.t.len(), 10_001);
    let err = max_error(&rec, "y", 0.0, 10.0, |t| two_pole_step(1e-5, t));
    assert!(err < 1e-8, "{solver}: max error {err} on the output grid");
}

/// `x' = -1000 x + x(t - 1)`, `x = 1` for `t <= 0`: a stiff loop through a transport delay.
/// Method of steps: on `[k, k + 1]`, with `s = t - k`, `x = c_k + e^(-1000 s) P_k(s)`. On
/// `[0, 1]` the delayed term is 1: `c_0 = 1/1000`, `P_0 = 1 - 1/1000`. On the next interval
/// the delayed term is the previous piece, and `x' + 1000 x = c_k + e^(-1000 s) P_k(s)` is
/// solved by `c_{k+1} = c_k / 1000` and `P_{k+1}' = P_k` (since
/// `(e^(-as) Q)' + a e^(-as) Q = e^(-as) Q'`), `P_{k+1}(0) = x(k + 1) - c_{k+1}` with
/// `x(k + 1) = c_k + e^(-1000) P_k(1)`: a polynomial of degree `k` times an exponential, plus a
/// constant, integrated exactly below. The solution falls from 1 to 1e-3, 1e-6, 1e-9 ... on the
/// successive intervals; each interval's error must stay within rtol of its own scale (plus
/// 1e-12, a hundred atols), so the small later pieces are tracked, not just swamped.
#[test]
fn stiff_dde_matches_method_of_steps() {
    let a = 1000.0;
    let mut pieces: Vec<(f64, Vec<f64>)> = vec![(1.0 / a, vec![1.0 - 1.0 / a])];
    for _ in 1..4 {
        let (c, p) = pieces.last().unwrap().clone();
        let x_end = c + (-a).exp() * p.iter().sum::<f64>();
        let c_next = c / a;
        let mut q = vec![x_end - c_next];
        q.extend(p.iter().enumerate().map(|(i, v)| v / (i + 1) as f64));
        pieces.push((c_next, q));
    }
    let exact = |t: f64| {
        let k = (t.floor() as usize).min(3);
        let s = t - k as f64;
        let (c, p) = &pieces[k];
        c + (-a * s).exp() * p.iter().rev().fold(0.0, |acc, v| acc * s + v)
    };
    for solver in ["rodas4", "auto"] {
        let (rec, stats) = run(&format!(
            "simulation: {{stop: 4, solver: {solver}, rtol: 1e-8, atol: 1e-14}}\n\
         blocks:\n  x: {{type: integrator, initial: 1, in: [dx]}}\n  \
         xd: {{type: transport_delay, delay: 1, initial: 1, in: [x]}}\n  \
         k: {{type: gain, gain: 1000, in: [x]}}\n  \
         dx: {{type: sum, signs: \"-+\", in: [k, xd]}}\nrecord: [x]\n"
        ));
        // The corners of the delayed signal at t = 1, 2, 3 (images of the start) are landed on.
        assert!(stats.breakpoints >= 3, "{stats:?}");
        for k in 0..4 {
            let (lo, hi) = (k as f64, k as f64 + 1.0);
            let scale = max_error(&rec, "x", lo, hi, |_| 0.0);
            let err = max_error(&rec, "x", lo, hi, exact);
            let bound = 1e-8 * scale + 1e-12;
            assert!(
                err <= bound,
                "{solver} on [{lo}, {hi}]: error {err:e}, bound {bound:e}"
            );
        }
    }
}

/// A ramp from -1 with slope 1 through a saturation to [-0.5, 0.5] into the stiff two-pole
/// plant: the input leaves the lower limit at t = 0.5 and reaches the upper one at t = 1.5,
/// two corners the solver finds as zero crossings (no breakpoint declares them). With the
/// plant's unit-ramp response `r(t) = t - (1 + ε) + e^(-t)/(1 - ε) - ε² e^(-t/ε)/(1 - ε)`
/// (partial fractions of `1/(s² (s + 1)(ε s + 1))`) and step response `y_step` above,
/// `y = -0.5 y_step(t) + r(t - 0.5) - r(t - 1.5)`. Within 10 rtol of the unit-size output.
#[test]
fn saturation_corners_on_a_stiff_plant() {
    let eps = 1e-5;
    let ramp = |t: f64| {
        if t < 0.0 {
            0.0
        } else {
            t - (1.0 + eps) + (-t).exp() / (1.0 - eps) - eps * eps * (-t / eps).exp() / (1.0 - eps)
        }
    };
    for solver in ["rodas4", "auto"] {
        let (rec, stats) = run(&format!(
        "params: {{eps: 1e-5}}\nsimulation: {{stop: 5, solver: {solver}, rtol: 1e-9, atol: 1e-12}}\n\
         blocks:\n  u: {{type: ramp, initial: -1}}\n  \
         us: {{type: saturation, lower: -0.5, upper: 0.5, in: [u]}}\n  \
         y: {{type: transfer_fcn, tf: \"1/((s + 1)*(eps*s + 1))\", in: [us]}}\nrecord: [y]\n"
    ));
        assert_eq!(stats.events, 2, "{stats:?}");
        for corner in [0.5, 1.5] {
            assert!(
                rec.t.iter().any(|&t| (t - corner).abs() < 1e-12),
                "no step ends at the corner {corner}"
            );
        }
        let err = max_error(&rec, "y", 0.0, 5.0, |t| {
            -0.5 * two_pole_step(eps, t) + ramp(t - 0.5) - ramp(t - 1.5)
        });
        assert!(err < 1e-8, "{solver}: max error {err}");
    }
}

/// `auto` on a diagram that is not stiff (a 1 s lag driven by a sine): dopri5's stiffness
/// estimate `h·|λ|` stays far below 3.25, so it never switches and its rows are dopri5's, bit
/// for bit.
#[test]
fn auto_stays_explicit_on_a_non_stiff_diagram() {
    let diagram = |solver: &str| {
        format!(
            "simulation: {{stop: 20, solver: {solver}}}\n\
             blocks:\n  u: {{type: sine, frequency: 2}}\n  \
             y: {{type: transfer_fcn, tf: \"1/(s + 1)\", in: [u]}}\nrecord: [y]\n"
        )
    };
    let (explicit, a) = run(&diagram("dopri5"));
    let (auto, b) = run(&diagram("auto"));
    assert_eq!(a.accepted_steps, b.accepted_steps);
    assert_eq!(explicit.t, auto.t);
    assert_eq!(explicit.column("y"), auto.column("y"));
}

/// The TOM1A physics (the equations of the virtual rig's model, with its default constants)
/// as continuous blocks: a 0.05 s light channel and a 0.5 s fan beside the 20 s and 250 s
/// thermal modes, the bulb's 0.3 s dead time, the bilinear fan cooling. rodas4 at rtol 1e-8
/// against dopri5 at rtol 1e-12 (whose error is four orders below): every signal within
/// 10 rtol of its peak (35 °C, 44 %, 900 rpm) at every second.
#[test]
fn tom1a_physics_rodas4_against_tight_dopri5() {
    let diagram = |solver: &str, rtol: &str| {
        format!(
            "params: {{Ta: 25, Ks: 0.01, a0: 0.0475, a_fan: 0.05, Td: 0.3, Kc: 0.02, Tc: 250, n_max: 6000,\n\
                       T_fan: 0.5, kb: 0.6, kl: 0.4, L_amb: 2, T_L: 0.05}}\n\
             simulation: {{stop: 600, solver: {solver}, rtol: {rtol}, atol: 1e-12, output_step: 1}}\n\
             blocks:\n  \
             bulb: {{type: step, time: 1, final: 50}}\n  \
             fan: {{type: step, time: 300, initial: 5, final: 15}}\n  \
             led: {{type: step, time: 450, final: 30}}\n  \
             ud: {{type: transport_delay, delay: Td, in: [bulb]}}\n  \
             d_th1: {{type: fcn, inputs: 3, expr: \"Ks*u1 - (a0 + a_fan*u2/n_max)*u3\", in: [ud, n, th1]}}\n  \
             th1: {{type: integrator, in: [d_th1]}}\n  \
             th2: {{type: transfer_fcn, tf: \"Kc/(Tc*s + 1)\", in: [ud]}}\n  \
             d_n: {{type: fcn, inputs: 2, expr: \"(n_max*u1/100 - u2)/T_fan\", in: [fan, n]}}\n  \
             n: {{type: integrator, initial: 300, in: [d_n]}}\n  \
             d_L: {{type: fcn, inputs: 3, expr: \"(L_amb + kb*u1 + kl*u2 - u3)/T_L\", in: [bulb, led, L]}}\n  \
             L: {{type: integrator, initial: 2, in: [d_L]}}\n  \
             T: {{type: fcn, inputs: 2, expr: \"Ta + u1 + u2\", in: [th1, th2]}}\n\
             record: [T, L, n]\n"
        )
    };
    let (stiff, _) = run(&diagram("rodas4", "1e-8"));
    let (reference, _) = run(&diagram("dopri5", "1e-12"));
    assert_eq!(stiff.t, reference.t);
    for (name, peak) in [("T", 35.0), ("L", 44.0), ("n", 900.0)] {
        let a = stiff.column(name).unwrap();
        let b = reference.column(name).unwrap();
        let diff = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(diff < 10.0 * 1e-8 * peak, "{name}: max difference {diff:e}");
    }
}

/// `x1' = -3 x1 + 2 x2`, `x2' = x1 - 5 x2` wired from integrators, gains and sums: the
/// Jacobian chained from the blocks' linear models is that matrix, exactly (every product is
/// of small integers).
#[test]
fn jacobian_from_linear_models_is_the_wired_matrix() {
    let mut model = compile_str(
        "blocks:\n  x1: {type: integrator, initial: 1, in: [d1]}\n  \
         x2: {type: integrator, initial: 2, in: [d2]}\n  \
         a11: {type: gain, gain: -3, in: [x1]}\n  a12: {type: gain, gain: 2, in: [x2]}\n  \
         a22: {type: gain, gain: -5, in: [x2]}\n  \
         d1: {type: sum, signs: \"++\", in: [a11, a12]}\n  \
         d2: {type: sum, signs: \"++\", in: [x1, a22]}\nrecord: [x1]\n",
        &[],
        &blocksim::registry(),
    )
    .unwrap();
    let state_of = |model: &blocksim_engine::Model, name: &str| {
        model.states_of(model.block_named(name).unwrap()).start
    };
    let (i1, i2) = (state_of(&model, "x1"), state_of(&model, "x2"));
    let mut x = vec![0.0; 2];
    x[i1] = 1.0;
    x[i2] = 2.0;
    let mut sys = System::new(&mut model);
    let mut work = JacobianWork::new(sys.model);
    let mut f0 = vec![0.0; 2];
    sys.rhs(0.0, &x, &mut f0, Side::Right);
    let source = sys.jacobian(0.0, &x, &f0, Side::Right, &mut work);
    assert_eq!(source, JacobianSource::LinearModels);
    let at = |jac: &[f64], r: usize, c: usize| jac[r * 2 + c];
    let entries = |jac: &[f64]| {
        [
            at(jac, i1, i1),
            at(jac, i1, i2),
            at(jac, i2, i1),
            at(jac, i2, i2),
        ]
    };
    assert_eq!(entries(&work.to_dense()), [-3.0, 2.0, 1.0, -5.0]);
    assert_eq!(work.reused, 0);
    // Elsewhere the blocks give the same models: the matrix is kept, not chained again.
    x[i1] = -7.0;
    sys.rhs(1.0, &x, &mut f0, Side::Right);
    sys.jacobian(1.0, &x, &f0, Side::Right, &mut work);
    assert_eq!(work.reused, 1);
    assert_eq!(entries(&work.to_dense()), [-3.0, 2.0, 1.0, -5.0]);
}

/// What the `lag` test blocks answer: the rate `a` of `x' = -a x + u` (in their linear model
/// too), and the key of the keyed one; how often each was asked for its model.
static LAG_RATE: AtomicU64 = AtomicU64::new(2);
static LAG_KEY: AtomicU64 = AtomicU64::new(0);
static KEYED_ASKED: AtomicUsize = AtomicUsize::new(0);
static PLAIN_ASKED: AtomicUsize = AtomicUsize::new(0);

/// `x' = -a x + u`, `y = x`, its linear model `[-a], [1], [1], [0]`; keyed by `LAG_KEY` or
/// not (asked at every Jacobian).
struct Lag {
    keyed: bool,
}

impl Block for Lag {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_states(1)
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = x[0];
    }
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        dx[0] = -(LAG_RATE.load(Ordering::SeqCst) as f64) * x[0] + u[0];
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let asked = if self.keyed {
            &KEYED_ASKED
        } else {
            &PLAIN_ASKED
        };
        asked.fetch_add(1, Ordering::SeqCst);
        Some(LinearModel {
            a: vec![-(LAG_RATE.load(Ordering::SeqCst) as f64)],
            b: vec![1.0],
            c: vec![1.0],
            d: vec![0.0],
            ..LinearModel::default()
        })
    }
    fn linear_model_key(&self) -> Option<u64> {
        self.keyed.then(|| LAG_KEY.load(Ordering::SeqCst))
    }
}

/// A block's model is kept between Jacobians, and one with a key is asked again only when the
/// key changes ([`Block::linear_model_key`]): that is the promise the engine relies on, so a
/// keyed block that would answer differently under the same key (here: the rate changed, the
/// key not) keeps its old entry, and a new key brings the new one. The unkeyed block is asked
/// at every Jacobian; the matrix is chained again only when some model changed.
#[test]
fn a_keyed_linear_model_is_asked_again_only_when_its_key_changes() {
    let mut registry = blocksim::registry();
    type Build = fn(&mut BlockArgs) -> Result<Box<dyn Block>, BuildError>;
    let builds: [(&'static str, Build); 2] = [
        ("keyed_lag", |_| Ok(Box::new(Lag { keyed: true }))),
        ("plain_lag", |_| Ok(Box::new(Lag { keyed: false }))),
    ];
    for (name, build) in builds {
        registry.register(BlockType {
            name,
            summary: "x' = -a x + u (test block counting its linear models)",
            inputs: "u",
            outputs: "y",
            params: &[],
            build,
        });
    }
    let mut model = compile_str(
        "blocks:\n  c: {type: constant, value: 1}\n  k: {type: keyed_lag, in: [c]}\n  \
         p: {type: plain_lag, in: [c]}\nrecord: [k, p]\n",
        &[],
        &registry,
    )
    .unwrap();
    let state_of = |model: &blocksim_engine::Model, name: &str| {
        model.states_of(model.block_named(name).unwrap()).start
    };
    let (ik, ip) = (state_of(&model, "k"), state_of(&model, "p"));
    let mut sys = System::new(&mut model);
    let mut work = JacobianWork::new(sys.model);
    let (x, mut f0) = (vec![0.5, -0.25], vec![0.0; 2]);
    let mut jacobian = |sys: &mut System, work: &mut JacobianWork| {
        sys.rhs(0.0, &x, &mut f0, Side::Right);
        let source = sys.jacobian(0.0, &x, &f0, Side::Right, work);
        assert_eq!(source, JacobianSource::LinearModels);
        let jac = work.to_dense();
        assert_eq!((jac[ik * 2 + ip], jac[ip * 2 + ik]), (0.0, 0.0));
        (
            [jac[ik * 2 + ik], jac[ip * 2 + ip]],
            KEYED_ASKED.load(Ordering::SeqCst),
            PLAIN_ASKED.load(Ordering::SeqCst),
            work.reused,
        )
    };
    assert_eq!(jacobian(&mut sys, &mut work), ([-2.0, -2.0], 1, 1, 0));
    // Nothing changed: the keyed block is not asked, the plain one is, the matrix is kept.
    assert_eq!(jacobian(&mut sys, &mut work), ([-2.0, -2.0], 1, 2, 1));
    // The rate changes but the key does not: only the plain block's entry follows.
    LAG_RATE.store(3, Ordering::SeqCst);
    assert_eq!(jacobian(&mut sys, &mut work), ([-2.0, -3.0], 1, 3, 1));
    // A new key: the keyed block is asked again.
    LAG_KEY.store(1, Ordering::SeqCst);
    assert_eq!(jacobian(&mut sys, &mut work), ([-3.0, -3.0], 2, 4, 1));
    assert_eq!(jacobian(&mut sys, &mut work), ([-3.0, -3.0], 2, 5, 2));
}

/// `y = u³` with no linear model, for the per-block forward differences.
struct Cube;

impl Block for Cube {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"])
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = u[0] * u[0] * u[0];
    }
}

fn build_cube(_args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Cube))
}

/// `z' = -1000 z³ + u`, `y = z²`, `z(0) = 0.8`, with no linear model: a stateful block whose
/// four local sensitivities are all differenced.
struct CubicLag;

impl Block for CubicLag {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_states(1)
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0[0] = 0.8;
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = x[0] * x[0];
    }
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        dx[0] = -1000.0 * x[0] * x[0] * x[0] + u[0];
    }
}

fn build_cubic_lag(_args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(CubicLag))
}

/// The registry with the two test blocks without a linear model.
fn registry_with_unmodelled_blocks() -> blocksim_engine::registry::Registry {
    let mut registry = blocksim::registry();
    registry.register(BlockType {
        name: "cube",
        summary: "y = u^3 (test block without a linear model)",
        inputs: "u",
        outputs: "y",
        params: &[],
        build: build_cube,
    });
    registry.register(BlockType {
        name: "cubic_lag",
        summary: "z' = -1000 z^3 + u, y = z^2 (test block without a linear model)",
        inputs: "u",
        outputs: "y",
        params: &[],
        build: build_cubic_lag,
    });
    registry
}

/// Forward differences with Hairer's increment `δ = sqrt(eps·max(1e-5, |v|))` carry a
/// truncation error `|f''| δ / 2` and a rounding error about `eps |f| / δ`, both `O(sqrt(eps))`
/// (≈ 1.5e-8 at `|v| ~ 1`) relative to the entry and to `|f| / sqrt(|v|)` respectively; for the
/// smooth unit-scale cubics here 1e-6 is that bound with a margin of about 70.
const DIFFERENCE_RTOL: f64 = 1e-6;

/// Linear blocks around the two blocks without a model, three states:
/// `x' = -1000 c + 2 q + 3 w` with `c = x³` (cube) and `q = z²` (cubic_lag's output),
/// `z' = -1000 z³ + x` (cubic_lag's state), `w' = x - 5 w` (an integrator and gains). So
/// `J = [[-3000 x², 4 z, 3], [1, -3000 z², 0], [1, 0, -5]]` over `(x, z, w)`. Only the two
/// unmodelled blocks are differenced (the source says 2): their entries match the closed
/// form to the difference's accuracy, the entries of the linear part are exact (the
/// differenced `∂q/∂u` and `∂c/∂x` meet the `w` column only through exact zeros).
#[test]
fn blocks_without_linear_model_are_differenced_on_their_own() {
    let registry = registry_with_unmodelled_blocks();
    let mut model = compile_str(
        "blocks:\n  x: {type: integrator, initial: 0.5, in: [dx]}\n  \
         c: {type: cube, in: [x]}\n  q: {type: cubic_lag, in: [x]}\n  \
         w: {type: integrator, initial: 0.25, in: [dw]}\n  \
         kc: {type: gain, gain: -1000, in: [c]}\n  kq: {type: gain, gain: 2, in: [q]}\n  \
         kw: {type: gain, gain: 3, in: [w]}\n  \
         dx: {type: sum, signs: \"+++\", in: [kc, kq, kw]}\n  \
         k5: {type: gain, gain: -5, in: [w]}\n  \
         dw: {type: sum, signs: \"++\", in: [x, k5]}\nrecord: [x]\n",
        &[],
        &registry,
    )
    .unwrap();
    let state_of = |model: &blocksim_engine::Model, name: &str| {
        model.states_of(model.block_named(name).unwrap()).start
    };
    let (ix, iz, iw) = (
        state_of(&model, "x"),
        state_of(&model, "q"),
        state_of(&model, "w"),
    );
    let (xv, zv, wv) = (0.5, 0.8, 0.25);
    let mut x = vec![0.0; 3];
    (x[ix], x[iz], x[iw]) = (xv, zv, wv);
    let mut sys = System::new(&mut model);
    let mut work = JacobianWork::new(sys.model);
    let mut f0 = vec![0.0; 3];
    sys.rhs(0.0, &x, &mut f0, Side::Right);
    let source = sys.jacobian(0.0, &x, &f0, Side::Right, &mut work);
    assert_eq!(source, JacobianSource::PerBlockDifferences { blocks: 2 });
    let jac = work.to_dense();
    let at = |r: usize, c: usize| jac[r * 3 + c];
    // The bound of DIFFERENCE_RTOL: relative to the entry (truncation) plus the rounding
    // term's scale `|f_r| / sqrt(|x_c|)` (∂z'/∂x = 1 is differenced from z' ≈ -511).
    for (r, c, exact) in [
        (ix, ix, -3000.0 * xv * xv),
        (ix, iz, 4.0 * zv),
        (iz, ix, 1.0),
        (iz, iz, -3000.0 * zv * zv),
    ] {
        let got = at(r, c);
        let bound = DIFFERENCE_RTOL * (exact.abs() + f0[r].abs() / x[c].abs().sqrt());
        assert!(
            (got - exact).abs() <= bound,
            "J[{r}][{c}] = {got}, closed form {exact}, bound {bound:e}"
        );
    }
    for (r, c, exact) in [
        (ix, iw, 3.0),
        (iz, iw, 0.0),
        (iw, ix, 1.0),
        (iw, iz, 0.0),
        (iw, iw, -5.0),
    ] {
        assert_eq!(at(r, c), exact, "J[{r}][{c}]");
    }
    // A differenced chain is not reused as exact: the next call chains again.
    sys.rhs(0.0, &x, &mut f0, Side::Right);
    sys.jacobian(0.0, &x, &f0, Side::Right, &mut work);
    assert_eq!(work.reused, 0);
}

/// `x' = -1000 x³`, `x(0) = 1`, through a block without a linear model: that block alone is
/// differenced (`-3000 x²` = -3000 at the start, to the difference's `O(sqrt(eps))` relative
/// error), and the run matches the closed form `x = 1/sqrt(1 + 2000 t)` within 10 rtol.
#[test]
fn block_without_linear_model_is_differenced_and_run() {
    let registry = registry_with_unmodelled_blocks();
    let yaml = "simulation: {stop: 2, solver: rodas4, rtol: 1e-9, atol: 1e-12}\n\
         blocks:\n  x: {type: integrator, initial: 1, in: [dx]}\n  \
         c: {type: cube, in: [x]}\n  dx: {type: gain, gain: -1000, in: [c]}\nrecord: [x]\n";
    let mut model = compile_str(yaml, &[], &registry).unwrap();
    {
        let x = [1.0];
        let mut sys = System::new(&mut model);
        let mut work = JacobianWork::new(sys.model);
        let mut f0 = [0.0];
        sys.rhs(0.0, &x, &mut f0, Side::Right);
        let source = sys.jacobian(0.0, &x, &f0, Side::Right, &mut work);
        assert_eq!(source, JacobianSource::PerBlockDifferences { blocks: 1 });
        let jac = work.to_dense()[0];
        assert!((jac + 3000.0).abs() < 3000.0 * DIFFERENCE_RTOL, "{jac}");
    }
    let mut rec = MemoryRecorder::new();
    simulate(&mut model, &mut rec).unwrap();
    let err = max_error(&rec, "x", 0.0, 2.0, |t| 1.0 / (1.0 + 2000.0 * t).sqrt());
    assert!(err < 1e-8, "max error {err}");
}

/// The step response of a cascade of lags `1/(τ_i s + 1)` with distinct `τ_i`, at its `n`-th
/// stage: partial fractions of `1/(s Π (τ_i s + 1))` give
/// `y_n = 1 - Σ_i τ_i^(n-1) e^(-t/τ_i) / Π_(j≠i) (τ_i - τ_j)`.
fn lag_cascade_step(taus: &[f64], t: f64) -> f64 {
    let n = taus.len();
    let sum: f64 = (0..n)
        .map(|i| {
            let den: f64 = (0..n)
                .filter(|&j| j != i)
                .map(|j| taus[i] - taus[j])
                .product();
            taus[i].powi(n as i32 - 1) * (-t / taus[i]).exp() / den
        })
        .sum();
    1.0 - sum
}

/// A chain of 400 lags (see [`lag_chain`]) driven by a unit step: the run's size for the
/// sparse path of the stiff-solver issue. It takes that path: each lag's derivative reads its
/// own state and, through the strictly proper lag before it (no feedthrough), that lag's
/// state, so `J` has 400 + 399 = 799 structural entries. Its first three stages against the
/// closed form above within 1e-7 at rtol 1e-8.
#[test]
fn chain_of_400_lags_matches_the_cascade_closed_form() {
    let (taus, yaml) = lag_chain(
        400,
        "stop: 2, solver: rodas4, rtol: 1e-8, atol: 1e-10",
        "y0, y1, y2",
    );
    let (rec, stats) = run(&yaml);
    // The steps and evaluations BENCHMARKS.md records (`--nocapture`).
    eprintln!("400 lags, rodas4: {stats:?}");
    assert_eq!(
        stats.jacobian,
        Some(LinearAlgebra::Sparse { n: 400, nnz: 799 })
    );
    for stage in 0..3 {
        let err = max_error(&rec, &format!("y{stage}"), 0.0, 2.0, |t| {
            if t < 0.0 {
                0.0
            } else {
                lag_cascade_step(&taus[..=stage], t)
            }
        });
        assert!(err < 1e-7, "stage {stage}: max error {err:e}");
    }
}

/// The same 50-lag chain (see [`lag_chain`]) with its Jacobian forced dense and forced sparse:
/// both paths solve the same linear systems, so they differ only in rounding (the order of
/// the LUs' operations): the same accepted and rejected steps, every recorded stage within
/// 1e-12 (ten thousand times below the run's rtol of 1e-8) of the other's on a 0.01 s grid,
/// and the first three stages within 1e-7 of the closed form, as for 400 lags.
#[test]
fn dense_and_sparse_paths_give_the_same_solution_on_50_lags() {
    let record: Vec<String> = (0..50).map(|k| format!("y{k}")).collect();
    let (taus, yaml) = lag_chain(
        50,
        "stop: 2, solver: rodas4, rtol: 1e-8, atol: 1e-10, output_step: 0.01",
        &record.join(", "),
    );
    let (dense, dense_stats) = with_forced_storage(Storage::Dense, || run(&yaml));
    let (sparse, sparse_stats) = with_forced_storage(Storage::Sparse, || run(&yaml));
    assert_eq!(dense_stats.jacobian, Some(LinearAlgebra::Dense { n: 50 }));
    assert_eq!(
        sparse_stats.jacobian,
        Some(LinearAlgebra::Sparse { n: 50, nnz: 99 })
    );
    assert_eq!(
        (dense_stats.accepted_steps, dense_stats.rejected_steps),
        (sparse_stats.accepted_steps, sparse_stats.rejected_steps)
    );
    assert_eq!(dense.t, sparse.t);
    assert_eq!(dense.t.len(), 201);
    for name in &record {
        let (a, b) = (dense.column(name).unwrap(), sparse.column(name).unwrap());
        let diff = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(diff < 1e-12, "{name}: dense and sparse differ by {diff:e}");
    }
    for stage in 0..3 {
        let err = max_error(&sparse, &format!("y{stage}"), 0.0, 2.0, |t| {
            if t < 0.0 {
                0.0
            } else {
                lag_cascade_step(&taus[..=stage], t)
            }
        });
        assert!(err < 1e-7, "stage {stage}: max error {err:e}");
    }
}

/// The Jacobian's pattern comes from the model's structure (which block reads which signal,
/// through which feedthrough); it must hold every entry that a whole-system forward difference
/// finds non-zero. A derivative that does not read state `j` is computed from the same numbers
/// when `x_j` moves, so its difference is exactly zero: any non-zero outside the pattern is a
/// dependency the structure missed. Checked on the shipped diagrams without a rig (loops
/// through PI and PID controllers, delays, saturations, subsystems) and on the TOM1A physics
/// of `tom1a_physics_rodas4_against_tight_dopri5`, at the initial state and at a point away
/// from it (where a saturation or a product might hide an entry at the start).
#[test]
fn structural_pattern_covers_every_finite_difference_entry() {
    let tom1a_physics = "params: {Ta: 25, Ks: 0.01, a0: 0.0475, a_fan: 0.05, Td: 0.3, Kc: 0.02, \
        Tc: 250, n_max: 6000, T_fan: 0.5, kb: 0.6, kl: 0.4, L_amb: 2, T_L: 0.05}\n\
        blocks:\n  bulb: {type: step, time: 0, final: 50}\n  \
        fan: {type: step, time: 0, initial: 5, final: 15}\n  \
        led: {type: step, time: 0, final: 30}\n  \
        ud: {type: transport_delay, delay: Td, in: [bulb]}\n  \
        d_th1: {type: fcn, inputs: 3, expr: \"Ks*u1 - (a0 + a_fan*u2/n_max)*u3\", in: [ud, n, th1]}\n  \
        th1: {type: integrator, in: [d_th1]}\n  \
        th2: {type: transfer_fcn, tf: \"Kc/(Tc*s + 1)\", in: [ud]}\n  \
        d_n: {type: fcn, inputs: 2, expr: \"(n_max*u1/100 - u2)/T_fan\", in: [fan, n]}\n  \
        n: {type: integrator, initial: 300, in: [d_n]}\n  \
        d_L: {type: fcn, inputs: 3, expr: \"(L_amb + kb*u1 + kl*u2 - u3)/T_L\", in: [bulb, led, L]}\n  \
        L: {type: integrator, initial: 2, in: [d_L]}\n  \
        T: {type: fcn, inputs: 2, expr: \"Ta + u1 + u2\", in: [th1, th2]}\n\
        record: [T, L, n]\n";
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("diagrams");
    let mut models = vec![(
        "tom1a physics".to_string(),
        compile_str(tom1a_physics, &[], &blocksim::registry()).unwrap(),
    )];
    for name in [
        "fig01_feedforward.yaml",
        "fig03_rm_dtc_dipdt.yaml",
        "fig06_pid_2dof.yaml",
        "fig06_pid_block.yaml",
        "fig09_ipdt_saturated.yaml",
        "fig10_rm_dtc_ipdt.yaml",
        "fig15_dipdt_integrator_limited.yaml",
    ] {
        let model =
            blocksim_engine::compile::compile_file(&root.join(name), &[], &blocksim::registry())
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        models.push((name.to_string(), model));
    }
    for (name, mut model) in models {
        let n = model.num_states();
        let x0 = model.initial_state();
        let pattern = JacobianWork::new(&model).pattern().clone();
        assert_eq!(pattern.n, n, "{name}");
        let mut sys = System::new(&mut model);
        let mut found = 0;
        for point in 0..2 {
            let x: Vec<f64> = (0..n)
                .map(|i| x0[i] + point as f64 * 0.1 * (1.0 + i as f64))
                .collect();
            let (mut f0, mut f1) = (vec![0.0; n], vec![0.0; n]);
            sys.rhs(0.5, &x, &mut f0, Side::Right);
            for j in 0..n {
                let mut xp = x.clone();
                xp[j] += 1e-6 * (1.0 + x[j].abs());
                sys.rhs(0.5, &xp, &mut f1, Side::Right);
                for i in 0..n {
                    if f1[i] != f0[i] {
                        found += 1;
                        assert!(
                            pattern.contains(i, j),
                            "{name}: d(dx{i}/dt)/dx{j} = {:e} by differences, outside the pattern",
                            (f1[i] - f0[i]) / (xp[j] - x[j])
                        );
                    }
                }
            }
        }
        // Every diagram here is a loop: some derivative reads some state, so the check is not
        // vacuous.
        eprintln!(
            "{name}: {n} states, {} in the pattern, {found} non-zero differences",
            pattern.nnz()
        );
        assert!(found > 0, "{name}: no non-zero difference");
    }
}
