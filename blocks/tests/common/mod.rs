//! Helpers shared by the integration tests: building blocks through the registry, a tiny
//! complex type and solve, a fixed-step RK4 driver with event location for one block.

#![allow(dead_code)]

use blocksim_engine::block::Block;
use blocksim_engine::load::expr::Scope;
use blocksim_engine::load::spec::{BlockSpec, Inputs, Value};
use blocksim_engine::registry::{BlockArgs, BuildError, Registry};

pub fn n(x: f64) -> Value {
    Value::Number(x)
}

pub fn s(x: &str) -> Value {
    Value::Text(x.to_string())
}

pub fn list(xs: &[f64]) -> Value {
    Value::List(xs.iter().map(|&x| Value::Number(x)).collect())
}

pub fn rows(rs: &[&[f64]]) -> Value {
    Value::List(rs.iter().map(|r| list(r)).collect())
}

/// Build `ty` from `fields` with the scope `params`, as the loader does.
pub fn build_with(
    ty: &str,
    fields: &[(&str, Value)],
    params: &[(&str, f64)],
) -> Result<Box<dyn Block>, BuildError> {
    let registry: Registry = blocksim_blocks::standard_registry();
    let bt = registry
        .get(ty)
        .unwrap_or_else(|| panic!("type {ty} registered"));
    let mut spec = BlockSpec {
        kind: ty.to_string(),
        inputs: Inputs::None,
        fields: Default::default(),
    };
    for (k, v) in fields {
        spec.fields.insert(k.to_string(), v.clone());
    }
    let mut scope = Scope::default();
    for (k, v) in params {
        scope.values.insert(k.to_string(), *v);
    }
    let mut args = BlockArgs::new(bt, &spec.fields, &scope);
    (bt.build)(&mut args)
}

pub fn build(ty: &str, fields: &[(&str, Value)]) -> Result<Box<dyn Block>, BuildError> {
    build_with(ty, fields, &[])
}

/// The error of a build that must fail.
pub fn build_err(ty: &str, fields: &[(&str, Value)]) -> BuildError {
    match build(ty, fields) {
        Ok(_) => panic!("building {ty} with {fields:?} should fail"),
        Err(e) => e,
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct C {
    pub re: f64,
    pub im: f64,
}

impl C {
    pub fn new(re: f64, im: f64) -> C {
        C { re, im }
    }
    pub fn add(self, o: C) -> C {
        C::new(self.re + o.re, self.im + o.im)
    }
    pub fn sub(self, o: C) -> C {
        C::new(self.re - o.re, self.im - o.im)
    }
    pub fn mul(self, o: C) -> C {
        C::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
    pub fn div(self, o: C) -> C {
        let d = o.re * o.re + o.im * o.im;
        C::new(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }
    pub fn real(x: f64) -> C {
        C::new(x, 0.0)
    }
}

/// Horner evaluation of an ascending real polynomial at a complex point.
pub fn poly_eval(p: &[f64], s: C) -> C {
    p.iter()
        .rev()
        .fold(C::real(0.0), |acc, &c| acc.mul(s).add(C::real(c)))
}

/// Solve `M v = r` (M n x n row-major) by Gaussian elimination with partial pivoting.
pub fn solve(mut m: Vec<C>, mut r: Vec<C>) -> Vec<C> {
    let n = r.len();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| m[i * n + k].abs().total_cmp(&m[j * n + k].abs()))
            .unwrap();
        if p != k {
            for j in 0..n {
                m.swap(k * n + j, p * n + j);
            }
            r.swap(k, p);
        }
        let piv = m[k * n + k];
        for i in k + 1..n {
            let f = m[i * n + k].div(piv);
            for j in k..n {
                let v = m[k * n + j];
                m[i * n + j] = m[i * n + j].sub(f.mul(v));
            }
            let v = r[k];
            r[i] = r[i].sub(f.mul(v));
        }
    }
    let mut v = vec![C::real(0.0); n];
    for k in (0..n).rev() {
        let mut acc = r[k];
        for j in k + 1..n {
            acc = acc.sub(m[k * n + j].mul(v[j]));
        }
        v[k] = acc.div(m[k * n + k]);
    }
    v
}

/// `C (sI - A)^-1 B + D` for a single-input single-output model.
pub fn siso_response(a: &[f64], b: &[f64], c: &[f64], d: f64, s: C) -> C {
    let n = b.len();
    let mut m = vec![C::real(0.0); n * n];
    for i in 0..n {
        for j in 0..n {
            let diag = if i == j { s } else { C::real(0.0) };
            m[i * n + j] = diag.sub(C::real(a[i * n + j]));
        }
    }
    let v = solve(m, b.iter().map(|&x| C::real(x)).collect());
    v.iter()
        .zip(c)
        .fold(C::real(d), |acc, (vi, &ci)| acc.add(vi.mul(C::real(ci))))
}

/// One RK4 step of a block driven by `u(t)` (inputs a function of time only).
pub fn rk4(b: &dyn Block, t: f64, x: &[f64], h: f64, u: &dyn Fn(f64) -> Vec<f64>) -> Vec<f64> {
    let n = x.len();
    let f = |t: f64, x: &[f64]| {
        let mut dx = vec![0.0; n];
        b.derivative(t, x, &u(t), &mut dx);
        dx
    };
    let add = |x: &[f64], k: &[f64], c: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(x, k)| x + c * k).collect()
    };
    let k1 = f(t, x);
    let k2 = f(t + h / 2.0, &add(x, &k1, h / 2.0));
    let k3 = f(t + h / 2.0, &add(x, &k2, h / 2.0));
    let k4 = f(t + h, &add(x, &k3, h));
    (0..n)
        .map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        .collect()
}

/// Simulate one block driven by `u(t)` from 0 to `stop` with RK4 steps of `h`, locating
/// zero crossings (strict sign changes) by bisection and calling `update_mode` just past them,
/// as the engine does. Returns `(t, y0)` after every step, and the event times.
pub fn drive(
    b: &mut dyn Block,
    u: &dyn Fn(f64) -> Vec<f64>,
    stop: f64,
    h: f64,
) -> (Vec<(f64, f64)>, Vec<f64>) {
    let ports = b.ports();
    let nz = ports.zero_crossings;
    let mut x = vec![0.0; ports.states];
    b.initial_state(&mut x);
    let mut t = 0.0;
    b.update_mode(t, &mut x, &u(t));
    let zf = |b: &dyn Block, t: f64, x: &[f64]| {
        let mut z = vec![0.0; nz];
        b.zero_crossings(t, x, &u(t), &mut z);
        z
    };
    let y0 = |b: &dyn Block, t: f64, x: &[f64]| {
        let mut y = vec![0.0; ports.outputs.len()];
        b.output(t, x, &u(t), &mut y);
        y[0]
    };
    let crossed = |z0: &[f64], z1: &[f64]| z0.iter().zip(z1).any(|(a, b)| a * b < 0.0);
    let mut out = vec![(t, y0(b, t, &x))];
    let mut events = Vec::new();
    while t < stop - 1e-12 {
        let h = h.min(stop - t);
        let z0 = zf(b, t, &x);
        let x1 = rk4(b, t, &x, h, u);
        if crossed(&z0, &zf(b, t + h, &x1)) {
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                let xm = rk4(b, t, &x, mid, u);
                if crossed(&z0, &zf(b, t + mid, &xm)) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            x = rk4(b, t, &x, hi, u);
            t += hi;
            events.push(t);
            b.update_mode(t, &mut x, &u(t));
        } else {
            x = x1;
            t += h;
        }
        out.push((t, y0(b, t, &x)));
    }
    (out, events)
}

/// Every event of `events` is within 1e-9 of one of `expected`, and every expected time has an
/// event.
pub fn assert_events(events: &[f64], expected: &[f64]) {
    for &e in expected {
        assert!(
            events.iter().any(|t| (t - e).abs() < 1e-9),
            "no event near {e}: {events:?}"
        );
    }
    for &t in events {
        assert!(
            expected.iter().any(|e| (t - e).abs() < 1e-9),
            "unexpected event at {t}: expected {expected:?}"
        );
    }
}

/// The driven output equals `exact(t)` at every step end except within 1e-8 of a switching
/// time (where the step ends a hair before or after it).
pub fn assert_trace(trace: &[(f64, f64)], switches: &[f64], exact: &dyn Fn(f64) -> f64) {
    for &(t, y) in trace {
        if switches.iter().any(|s| (t - s).abs() < 1e-8) {
            continue;
        }
        assert!(
            (y - exact(t)).abs() < 1e-12,
            "y({t}) = {y}, expected {}",
            exact(t)
        );
    }
}
