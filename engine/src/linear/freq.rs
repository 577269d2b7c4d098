//! Frequency responses and loop measures on top of [`crate::linear`].
//!
//! # Why this exists
//!
//! `blocksim freq` answers "what is the response from this point to those signals at these
//! frequencies" and "how robust is this loop" (gain and phase margins, the sensitivity peaks
//! `M_s`, `M_t` of the paper's (43)) for diagrams with exact dead times, where the usual
//! rational tools only approximate.
//!
//! # Conventions
//!
//! * Frequencies are angular (rad/s); `s = jω`.
//! * Magnitudes in dB are `20 log10 |H|`; phases in degrees, unwrapped along the frequency grid
//!   (each step changes the phase by less than 180°; start on the principal value of the first
//!   frequency). Unwrapping needs a grid fine enough that the phase moves less than 180° between
//!   neighbours; with a delay `D` that means `Δω < π / D`.
//! * Loops: [`loop_transfer`] opens the loop at a signal (its consumers read the test input `r`
//!   instead of the signal) and returns `L(jω) = -(signal / r)`, so that for a loop with
//!   *negative feedback* `S = 1/(1 + L)` and `T = L/(1 + L)` are the usual sensitivity and
//!   complementary sensitivity at that point.
//!
//! # Loop measures and their accuracy
//!
//! [`loop_measures`] works on the Nyquist curve `L(jω)` over the given grid, never on a Bode
//! approximation, and assumes nothing about stability: it is valid for unstable open loops too
//! (whether the closed loop is stable is the Nyquist criterion's business, not the margins').
//! * gain crossovers: `|L| = 1`, located by Brent's root finder on `ln|L|` in `ln ω` between
//!   grid neighbours of opposite sign; the phase margin there is `∠L + 180°`, wrapped to
//!   (-180°, 180°];
//! * phase crossovers: the curve crosses the negative real axis: `Im L / |L| = 0` with
//!   `Re L < 0`, located the same way; the gain margin there is `1/|L|` (in dB,
//!   `-20 log10 |L|`);
//! * `M_s = max |1/(1+L)|`, `M_t = max |L/(1+L)|`: the grid maximum, then refined by Brent's
//!   minimizer (golden section with parabolic steps) on the bracket of the grid neighbours, to
//!   a relative 1e-10 in ω; a peak at the end of the grid is reported as such.
//!
//! Every crossing between two grid points of the same sign is missed (two crossings closer
//! than the grid spacing), as in any sampled method: use a fine enough grid.

pub use nalgebra::Complex;

use crate::linear::{InputPoint, LinearError, LinearSystem, Linearization, Result};

/// `n` log-spaced frequencies from `lo` to `hi` inclusive (`0 < lo < hi`, `n >= 2`; `n = 1`
/// with `lo == hi` gives one point).
pub fn log_space(lo: f64, hi: f64, n: usize) -> Result<Vec<f64>> {
    let bad = |message: String| LinearError::Invalid {
        what: "omega range".into(),
        message,
    };
    if lo.is_nan() || lo <= 0.0 || !hi.is_finite() || !lo.is_finite() {
        return Err(bad(format!(
            "the bounds must be finite and > 0, got {lo}:{hi}"
        )));
    }
    if n == 0 {
        return Err(bad("at least one point is needed".into()));
    }
    if n == 1 {
        return if lo == hi {
            Ok(vec![lo])
        } else {
            Err(bad("one point needs lo == hi".into()))
        };
    }
    if hi <= lo {
        return Err(bad(format!("need lo < hi, got {lo}:{hi}")));
    }
    let (a, b) = (lo.ln(), hi.ln());
    Ok((0..n)
        .map(|k| {
            if k == 0 {
                lo
            } else if k == n - 1 {
                hi
            } else {
                (a + (b - a) * k as f64 / (n - 1) as f64).exp()
            }
        })
        .collect())
}

/// Check a list of frequencies: finite, >= 0, strictly increasing.
pub fn check_omegas(omegas: &[f64]) -> Result<()> {
    if omegas.is_empty() {
        return Err(LinearError::Invalid {
            what: "omega".into(),
            message: "no frequency given".into(),
        });
    }
    for (k, &w) in omegas.iter().enumerate() {
        if !w.is_finite() || w < 0.0 {
            return Err(LinearError::Invalid {
                what: "omega".into(),
                message: format!("frequencies must be finite and >= 0, got {w}"),
            });
        }
        if k > 0 && w <= omegas[k - 1] {
            return Err(LinearError::Invalid {
                what: "omega".into(),
                message: format!(
                    "frequencies must increase strictly, got {} then {w}",
                    omegas[k - 1]
                ),
            });
        }
    }
    Ok(())
}

/// The response from one input to several outputs on a grid.
#[derive(Clone, Debug)]
pub struct FreqResponse {
    /// The grid, in rad/s, ascending.
    pub omega: Vec<f64>,
    /// The input point's name.
    pub input: String,
    /// The outputs' names, the order of `values`.
    pub outputs: Vec<String>,
    /// `values[o][k]`: output `o` at `omega[k]`.
    pub values: Vec<Vec<Complex<f64>>>,
}

impl FreqResponse {
    /// `20 log10 |H|` of output `o`.
    pub fn mag_db(&self, o: usize) -> Vec<f64> {
        self.values[o].iter().map(|v| mag_db(*v)).collect()
    }

    /// The unwrapped phase of output `o`, in degrees.
    pub fn phase_deg(&self, o: usize) -> Vec<f64> {
        unwrapped_phase_deg(&self.values[o])
    }

    /// CSV: `omega`, then per output `<name>_re,<name>_im,<name>_mag_db,<name>_phase_deg`.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::from("omega");
        for name in &self.outputs {
            let _ = write!(out, ",{name}_re,{name}_im,{name}_mag_db,{name}_phase_deg");
        }
        out.push('\n');
        let mags: Vec<Vec<f64>> = (0..self.outputs.len()).map(|o| self.mag_db(o)).collect();
        let phases: Vec<Vec<f64>> = (0..self.outputs.len()).map(|o| self.phase_deg(o)).collect();
        for (k, w) in self.omega.iter().enumerate() {
            let _ = write!(out, "{w:?}");
            for o in 0..self.outputs.len() {
                let v = self.values[o][k];
                let _ = write!(
                    out,
                    ",{:?},{:?},{:?},{:?}",
                    v.re + 0.0,
                    v.im + 0.0,
                    mags[o][k],
                    phases[o][k] + 0.0
                );
            }
            out.push('\n');
        }
        out
    }
}

/// `20 log10 |v|`.
pub fn mag_db(v: Complex<f64>) -> f64 {
    20.0 * v.norm().log10()
}

/// Phases in degrees, unwrapped along the sequence (module docs).
pub fn unwrapped_phase_deg(values: &[Complex<f64>]) -> Vec<f64> {
    let mut out = Vec::with_capacity(values.len());
    let mut prev: Option<f64> = None;
    for v in values {
        let p = v.arg().to_degrees();
        let q = match prev {
            None => p,
            Some(last) => p + 360.0 * ((last - p) / 360.0).round(),
        };
        out.push(q);
        prev = Some(q);
    }
    out
}

/// The exact response of a [`LinearSystem`] with one input on a grid of `ω`.
pub fn response(sys: &LinearSystem, omegas: &[f64]) -> Result<FreqResponse> {
    check_omegas(omegas)?;
    if sys.inputs.len() != 1 {
        return Err(LinearError::Invalid {
            what: "frequency response".into(),
            message: format!(
                "exactly one input point is needed, got {}",
                sys.inputs.len()
            ),
        });
    }
    let ny = sys.outputs.len();
    let mut values = vec![Vec::with_capacity(omegas.len()); ny];
    for &w in omegas {
        let h = sys.eval_omega(w)?;
        for (o, col) in values.iter_mut().enumerate() {
            col.push(h[(o, 0)]);
        }
    }
    Ok(FreqResponse {
        omega: omegas.to_vec(),
        input: sys.inputs[0].clone(),
        outputs: sys.outputs.clone(),
        values,
    })
}

/// The open loop at `signal`: a [`LinearSystem`] whose single input opens the loop there and
/// whose single output is the signal itself; `L = -(its response)` ([`LoopSystem::eval`]).
pub fn loop_transfer(lin: &Linearization, signal: &str) -> Result<LoopSystem> {
    let sys = lin.system(&[InputPoint::open(signal)], &[signal.to_string()])?;
    Ok(LoopSystem { sys })
}

/// An opened loop (see [`loop_transfer`]).
#[derive(Clone, Debug)]
pub struct LoopSystem {
    /// The system from the test input at the opened signal to that signal, `-L(s)`.
    pub sys: LinearSystem,
}

impl LoopSystem {
    /// `L(jω)`, negative-feedback convention.
    pub fn eval(&self, omega: f64) -> Result<Complex<f64>> {
        Ok(-self.sys.eval_omega(omega)?[(0, 0)])
    }
}

/// A gain or phase crossover.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Where (rad/s).
    pub omega: f64,
    /// `L` there.
    pub l: Complex<f64>,
    /// Gain crossover: the phase margin in degrees. Phase crossover: the gain margin in dB.
    pub margin: f64,
}

/// A peak of `|S|` or `|T|`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// The peak's magnitude (absolute, not dB), refined by Brent's method between grid points.
    pub value: f64,
    /// Where (rad/s).
    pub omega: f64,
    /// The maximum is at the first or last grid point (the true peak may lie outside).
    pub at_grid_end: bool,
}

/// Everything [`loop_measures`] finds.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopMeasures {
    /// Every gain crossover (`|L| = 1`) with its phase margin (degrees).
    pub gain_crossovers: Vec<Crossing>,
    /// Every crossing of the negative real axis with its gain margin (dB).
    pub phase_crossovers: Vec<Crossing>,
    /// The phase margin of smallest magnitude, if there is a gain crossover.
    pub phase_margin: Option<Crossing>,
    /// The gain margin of smallest magnitude in dB, if there is a phase crossover.
    pub gain_margin: Option<Crossing>,
    /// `M_s = max |1/(1+L)|`.
    pub ms: Peak,
    /// `M_t = max |L/(1+L)|`.
    pub mt: Peak,
}

/// Wrap degrees to (-180, 180].
fn wrap180(d: f64) -> f64 {
    let mut x = d % 360.0;
    if x <= -180.0 {
        x += 360.0;
    } else if x > 180.0 {
        x -= 360.0;
    }
    x
}

/// Margins and sensitivity peaks of `L` over a grid (module docs). `l` evaluates `L(jω)`.
pub fn loop_measures(
    mut l: impl FnMut(f64) -> Result<Complex<f64>>,
    omegas: &[f64],
) -> Result<LoopMeasures> {
    check_omegas(omegas)?;
    let values: Vec<Complex<f64>> = omegas.iter().map(|&w| l(w)).collect::<Result<_>>()?;
    let mut first_error: Option<LinearError> = None;
    // Functions of ln ω for the root finders; errors inside are kept and reported.
    let mut eval = |lw: f64| -> Complex<f64> {
        match l(lw.exp()) {
            Ok(v) => v,
            Err(e) => {
                first_error.get_or_insert(e);
                Complex::new(f64::NAN, f64::NAN)
            }
        }
    };

    let mut gain_crossovers = Vec::new();
    let mut phase_crossovers = Vec::new();
    for k in 1..omegas.len() {
        let (w0, w1) = (omegas[k - 1], omegas[k]);
        if w0 <= 0.0 {
            continue; // ln ω undefined at 0
        }
        let (v0, v1) = (values[k - 1], values[k]);
        // Gain crossover.
        let (g0, g1) = (v0.norm().ln(), v1.norm().ln());
        if g0.is_finite() && g1.is_finite() && (g0 < 0.0) != (g1 < 0.0) {
            let root = brent_root(|lw| eval(lw).norm().ln(), w0.ln(), w1.ln(), g0, g1);
            let w = root.exp();
            let v = eval(root);
            gain_crossovers.push(Crossing {
                omega: w,
                l: v,
                margin: wrap180(v.arg().to_degrees() + 180.0),
            });
        }
        // Negative real axis: sin(arg L) changes sign with Re L < 0 on both sides.
        let h = |v: Complex<f64>| v.im / v.norm();
        let (h0, h1) = (h(v0), h(v1));
        if h0.is_finite()
            && h1.is_finite()
            && (h0 < 0.0) != (h1 < 0.0)
            && (v0.re < 0.0 || v1.re < 0.0)
        {
            let root = brent_root(|lw| h(eval(lw)), w0.ln(), w1.ln(), h0, h1);
            let v = eval(root);
            if v.re < 0.0 && v.norm().is_finite() {
                phase_crossovers.push(Crossing {
                    omega: root.exp(),
                    l: v,
                    margin: -mag_db(v),
                });
            }
        }
    }
    let phase_margin = gain_crossovers
        .iter()
        .copied()
        .min_by(|a, b| a.margin.abs().total_cmp(&b.margin.abs()));
    let gain_margin = phase_crossovers
        .iter()
        .copied()
        .min_by(|a, b| a.margin.abs().total_cmp(&b.margin.abs()));

    let s_mag = |v: Complex<f64>| (Complex::new(1.0, 0.0) / (Complex::new(1.0, 0.0) + v)).norm();
    let t_mag = |v: Complex<f64>| (v / (Complex::new(1.0, 0.0) + v)).norm();
    let ms = peak(omegas, &values, s_mag, &mut eval);
    let mt = peak(omegas, &values, t_mag, &mut eval);
    if let Some(e) = first_error {
        return Err(e);
    }
    Ok(LoopMeasures {
        gain_crossovers,
        phase_crossovers,
        phase_margin,
        gain_margin,
        ms,
        mt,
    })
}

/// The maximum of `f(L(jω))`: the grid maximum refined by Brent's minimizer in ln ω.
fn peak(
    omegas: &[f64],
    values: &[Complex<f64>],
    f: impl Fn(Complex<f64>) -> f64,
    eval: &mut impl FnMut(f64) -> Complex<f64>,
) -> Peak {
    let mags: Vec<f64> = values.iter().map(|&v| f(v)).collect();
    let (k, &best) = mags
        .iter()
        .enumerate()
        .filter(|(_, m)| !m.is_nan())
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap_or((0, &f64::NAN));
    let n = omegas.len();
    let at_grid_end = n > 1 && (k == 0 || k == n - 1);
    if n < 3 || at_grid_end || omegas[k - 1] <= 0.0 || !best.is_finite() {
        return Peak {
            value: best,
            omega: omegas[k],
            at_grid_end,
        };
    }
    let (a, b) = (omegas[k - 1].ln(), omegas[k + 1].ln());
    let (x, fx) = brent_min(|lw| -f(eval(lw)), a, b, omegas[k].ln(), -best);
    if -fx >= best {
        Peak {
            value: -fx,
            omega: x.exp(),
            at_grid_end,
        }
    } else {
        Peak {
            value: best,
            omega: omegas[k],
            at_grid_end,
        }
    }
}

/// Brent's root finder (zeroin) on `[a, b]` with `f(a) = fa`, `f(b) = fb` of opposite signs (or
/// one zero). Converges to `~1e-14` in the argument.
pub(crate) fn brent_root(
    mut f: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
) -> f64 {
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let mut c = a;
    let mut fc = fa;
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 1e-15;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol * m.signum() };
        fb = f(b);
        if fb.is_nan() {
            return b;
        }
    }
    b
}

/// Brent's minimizer on `[a, b]` starting from `x` (with `f(x) = fx`): golden section with
/// parabolic interpolation, to a relative 1e-10. Returns `(x, f(x))`.
pub(crate) fn brent_min(
    mut f: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    x0: f64,
    fx0: f64,
) -> (f64, f64) {
    const CGOLD: f64 = 0.381_966_011_250_105;
    let (mut x, mut w, mut v) = (x0, x0, x0);
    let (mut fx, mut fw, mut fv) = (fx0, fx0, fx0);
    let mut d: f64 = 0.0;
    let mut e: f64 = 0.0;
    for _ in 0..200 {
        let xm = 0.5 * (a + b);
        let tol1 = 1e-10 * x.abs() + 1e-12;
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = e;
            if p.abs() < (0.5 * q * etemp).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        let fu = if fu.is_nan() { f64::INFINITY } else { fu };
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            v = w;
            fv = fw;
            w = x;
            fw = fx;
            x = u;
            fx = fu;
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                v = w;
                fv = fw;
                w = u;
                fw = fu;
            } else if fu <= fv || v == x || v == w {
                v = u;
                fv = fu;
            }
        }
    }
    (x, fx)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> Complex<f64> {
        Complex::new(re, im)
    }

    #[test]
    fn log_space_ends_exact() {
        let w = log_space(1e-3, 1e3, 7).unwrap();
        assert_eq!(w[0], 1e-3);
        assert_eq!(w[6], 1e3);
        assert!((w[3] - 1.0).abs() < 1e-12);
        assert!(log_space(0.0, 1.0, 3).is_err());
        assert!(log_space(2.0, 1.0, 3).is_err());
    }

    #[test]
    fn unwrap_follows_a_delay() {
        let d = 1.0;
        let w: Vec<f64> = (0..200).map(|k| 0.05 * k as f64).collect();
        let v: Vec<Complex<f64>> = w.iter().map(|&w| (c(0.0, -w * d)).exp()).collect();
        let p = unwrapped_phase_deg(&v);
        for (k, &wk) in w.iter().enumerate() {
            assert!((p[k] + wk.to_degrees()).abs() < 1e-9);
        }
    }

    /// `L = K e^(-s)/s`: |L| = K/ω; crossover ω = K, PM = 90° - K rad; phase crossover at π/2.
    #[test]
    fn margins_of_an_integrator_with_delay() {
        let k = 0.5;
        let l = |w: f64| Ok(c(k, 0.0) * c(0.0, -w).exp() / c(0.0, w));
        let grid = log_space(1e-2, 1e2, 400).unwrap();
        let m = loop_measures(l, &grid).unwrap();
        let pm = m.phase_margin.unwrap();
        assert!((pm.omega - k).abs() < 1e-12, "{pm:?}");
        assert!((pm.margin - (90.0 - k.to_degrees())).abs() < 1e-9);
        let gm = m.gain_margin.unwrap();
        assert!(
            (gm.omega - std::f64::consts::FRAC_PI_2).abs() < 1e-12,
            "{gm:?}"
        );
        assert!((gm.margin + 20.0 * (k / std::f64::consts::FRAC_PI_2).log10()).abs() < 1e-9);
        // M_s by brute force on a very fine grid near the peak.
        let fine = log_space(0.5, 3.0, 200_001).unwrap();
        let best = fine
            .iter()
            .map(|&w| (1.0 / (1.0 + l(w).unwrap())).norm())
            .fold(0.0, f64::max);
        assert!(
            (m.ms.value - best).abs() < 1e-9 * best,
            "{} vs {best}",
            m.ms.value
        );
        assert!(!m.ms.at_grid_end);
    }
}
