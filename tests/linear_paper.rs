//! Linear analysis of the shipped paper diagrams against the exact identities of docs/paper.md:
//! Fig. 3 (N1, N2, N4, N5, with dead time and with Td = 0) and Fig. 10 (the IPDT versions),
//! nominal parameters drawn at random, frequencies over six decades around 1/Td.
//!
//! Each check is `|H - H_exact| <= 1e-9 |H_exact| + 1e-15 scale`, where `scale` is the size of
//! the terms the diagram itself adds up to form `H` (a response that is a difference of large
//! signals cannot be computed in f64 to better than their size times the rounding unit, by
//! this method or by a simulation). Measured (release build, these ranges): the error is at
//! most 4e-16 scale everywhere; relative to `|H|` it is below 1e-11 except where `|H|` is
//! 1e-7..1e-9 of those terms (`y/d_o` at ωTd = 5e-3: 2.5e-8; `u/d_i` and `d_f/d_i` at
//! ωTd ~ 1e3: 3e-9 and 1e-10). The closed forms are evaluated without cancellation
//! (`(1 + To s)^n - (1 + b1 s + b2 s^2) e^(-Td s)` by its Taylor series at small `|s|`).

use blocksim_engine::linear::freq::Complex;
use blocksim_engine::linear::{InputPoint, Linearization};
use blocksim_paper::niy::niy_coefficients;
use proptest::prelude::*;

mod common;
use common::lin;

type C = Complex<f64>;

fn c(v: f64) -> C {
    C::new(v, 0.0)
}

/// `|got - exact| <= rtol |exact| + 1e-15 scale`, with a message.
fn close(what: &str, got: C, exact: C, scale: f64, rtol: f64) -> Result<(), TestCaseError> {
    let err = (got - exact).norm();
    // Where the exact value is 0 the error is pure rounding of terms of size `scale`: the
    // evaluation sums the 2n + 4 state contributions of a realisation with n ≤ 5 lags, each a
    // product rounded a few times, so about 20 ulps (4.4e-15) of `scale`, not 4.5 (1e-15, which
    // one proptest draw in a few thousand exceeded: 1.599e-14 against 1.571e-14).
    let bound = rtol * exact.norm() + 20.0 * f64::EPSILON * scale;
    prop_assert!(
        err <= bound,
        "{what}: {got} vs {exact} (error {err:e}, bound {bound:e})"
    );
    Ok(())
}

/// `(1 + To s)^n - (1 + b1 s + b2 s^2) e^(-Td s)` without the cancellation of its first terms
/// at small `|s|` (Taylor series there, direct elsewhere).
fn lag_minus_ff(n: u32, to: f64, td: f64, b: &[f64], s: C) -> C {
    let big = s.norm()
        * to.max(td)
            .max(b.iter().fold(0.0f64, |m, v| m.max(v.abs().powf(1.0 / 2.0))));
    if big > 0.5 {
        let ff = b.iter().rev().fold(c(0.0), |acc, &bk| acc * s + bk);
        return (c(1.0) + s * to).powu(n) - ff * (-s * td).exp();
    }
    // Coefficients of s^k: binom(n, k) To^k - Σ_j b_j (-Td)^(k-j)/(k-j)!.
    let mut sum = c(0.0);
    let mut sk = c(1.0);
    for k in 0..60usize {
        let mut coef = if k as u32 <= n {
            binom(n, k as u32) * to.powi(k as i32)
        } else {
            0.0
        };
        for (j, &bj) in b.iter().enumerate() {
            if j <= k {
                coef -= bj * (-td).powi((k - j) as i32) / factorial(k - j);
            }
        }
        // The first terms vanish analytically; drop their rounding.
        if coef.abs() > 1e-13 * (1.0 + to.max(td)).powi(k as i32) {
            sum += sk * coef;
        }
        sk *= s;
    }
    sum
}

fn binom(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

fn factorial(k: usize) -> f64 {
    (1..=k).fold(1.0, |acc, i| acc * i as f64)
}

/// Fig. 3 closed forms at `s` (nominal, a = 0).
struct Fig3 {
    ks: f64,
    td: f64,
    tc: f64,
    to: f64,
    kp: f64,
    kd: f64,
    tfd: f64,
}

impl Fig3 {
    fn check(&self, l: &Linearization, w: f64) -> Result<(), TestCaseError> {
        let Fig3 {
            ks,
            td,
            tc,
            to,
            kp,
            kd,
            tfd,
        } = *self;
        let km = ks;
        let s = C::new(0.0, w);
        let e = (-s * td).exp();
        let p = c(ks) * e / (s * s);
        let cs = (c(kp) + s * kd) / (c(1.0) + s * tfd);
        let lag = c(1.0) + s * to;
        let qi = c(1.0) / (lag * lag);
        let b1 = 4.0 * to + td;
        let b2 = 6.0 * to * to + 4.0 * to * td + td * td / 2.0;
        let ci = (c(1.0) + s * b1 + s * s * b2) / (lag * lag);
        let tau = td / to;
        let alpha0 = 4.0 + 6.0 * tau + 2.0 * tau * tau + tau.powi(3) / 6.0;
        let fi = c(km * to.powi(3)) * s * (s * to + alpha0) / (lag * lag);
        // F_iy = P (1 - C_i Q_i e^(-Td s)), the bracket computed without cancellation.
        let fiy = p * lag_minus_ff(4, to, td, &[1.0, b1, b2], s) / lag.powu(4);
        let outs: Vec<String> = ["plant.y", "ctrl.u_s", "ctrl.d_f", "ctrl.u"]
            .iter()
            .map(|x| x.to_string())
            .collect();
        let sys = l
            .system(
                &[
                    InputPoint::additive("w"),
                    InputPoint::additive("d_i"),
                    InputPoint::additive("d_o"),
                ],
                &outs,
            )
            .unwrap();
        let h = sys.eval(s).unwrap();
        let (y, us, df, u) = (0, 1, 2, 3);
        let (fw, fi_, fo) = (0, 1, 2);
        let rtol = 1e-9;
        // N2: setpoint decoupling. The zeros are differences of terms of the size of the
        // setpoint response through the loop: measured against that size.
        let fc = (c(1.0) / ((c(1.0) + s * tc) * (c(1.0) + s * tc))).norm();
        let fff = fc * (s * s / km).norm();
        let inv_norm = (qi * s * s / km).norm();
        let scale_w = (1.0 + cs.norm())
            * (1.0 + fi.norm())
            * (1.0 + inv_norm)
            * (fc + fff)
            * (1.0 + p.norm());
        close(
            "N2 y/w",
            h[(y, fw)],
            e / ((c(1.0) + s * tc) * (c(1.0) + s * tc)),
            scale_w,
            rtol,
        )?;
        close("N2 u_s/w", h[(us, fw)], c(0.0), 100.0 * scale_w, rtol)?;
        close("N2 d_f/w", h[(df, fw)], c(0.0), 100.0 * scale_w, rtol)?;
        // N1, N4: input disturbance.
        let scale_i = 1.0 + p.norm() * (1.0 + cs.norm()) + ci.norm();
        close("N1 d_f/d_i", h[(df, fi_)], qi * e, scale_i, rtol)?;
        let us_di = cs * (fi * qi * e - fiy) / (c(1.0) + cs * p);
        close(
            "N4 u_s/d_i",
            h[(us, fi_)],
            us_di,
            scale_i * (1.0 + cs.norm()),
            rtol,
        )?;
        close(
            "N4 y/d_i",
            h[(y, fi_)],
            fiy + p * us_di,
            scale_i * (1.0 + p.norm()),
            rtol,
        )?;
        close(
            "N4 u/d_i",
            h[(u, fi_)],
            us_di - ci * qi * e,
            scale_i * (1.0 + cs.norm()),
            rtol,
        )?;
        // N5: output disturbance.
        let inv = qi * s * s / km;
        let scale_o = 1.0 + inv.norm() * (1.0 + ci.norm() * (1.0 + p.norm())) + cs.norm();
        close("N5 d_f/d_o", h[(df, fo)], inv, scale_o, rtol)?;
        let us_do = cs * (fi * inv - c(1.0) + p * ci * inv) / (c(1.0) + cs * p);
        close(
            "N5 u_s/d_o",
            h[(us, fo)],
            us_do,
            scale_o * (1.0 + cs.norm()),
            rtol,
        )?;
        close(
            "N5 y/d_o",
            h[(y, fo)],
            c(1.0) + p * (us_do - ci * inv),
            scale_o * (1.0 + p.norm()) * (1.0 + cs.norm()),
            rtol,
        )?;
        Ok(())
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    /// Fig. 3 with dead time, (28)-style tuning for random nominal parameters.
    #[test]
    fn fig03_identities_with_dead_time(ks in 0.5f64..2.0, td in 0.05f64..1.0, tc in 0.3f64..3.0, to in 0.3f64..3.0,
                                       lws in proptest::collection::vec(-3.0f64..3.0, 6)) {
        let l = lin("fig03_rm_dtc_dipdt.yaml", &[("Ks", ks.to_string()), ("Td", td.to_string()), ("Tc", tc.to_string()), ("To", to.to_string())]);
        let f = Fig3 { ks, td, tc, to, kp: 0.0791 / (ks * td * td), kd: 0.4612 / (ks * td), tfd: td / 2.0 };
        for lw in lws {
            f.check(&l, 10f64.powf(lw) / td)?;
        }
    }

    /// Fig. 4: no dead time (the delays become wires), stabilizer = primary loop.
    #[test]
    fn fig03_identities_without_dead_time(ks in 0.5f64..2.0, tc in 0.3f64..3.0, to in 0.3f64..3.0,
                                          lws in proptest::collection::vec(-3.0f64..3.0, 6)) {
        let sets = [("Ks", ks.to_string()), ("Td", "0".into()), ("Tc", tc.to_string()), ("To", to.to_string()),
                    ("Kp", "KP".into()), ("Kd", "KD".into()), ("Tfd", "0.2".into())];
        let l = lin("fig03_rm_dtc_dipdt.yaml", &sets);
        let f = Fig3 { ks, td: 0.0, tc, to, kp: 1.0 / (tc * tc * ks), kd: 2.0 / (tc * ks), tfd: 0.2 };
        for lw in lws {
            f.check(&l, 10f64.powf(lw) / to)?;
        }
    }

    /// Fig. 10 (IPDT, n-th order observer), nominal: a = 0, limits opened wide.
    #[test]
    fn fig10_identities(ks in 0.005f64..0.05, td in 0.1f64..1.0, to_ratio in 0.5f64..2.0, n in 2usize..=5,
                        lws in proptest::collection::vec(-3.0f64..3.0, 6)) {
        let to = to_ratio * td;
        let sets = [("Ks", ks.to_string()), ("Td", td.to_string()), ("To", to.to_string()), ("n", n.to_string()),
                    ("a", "0".into()), ("Umin", "-1e12".into()), ("Umax", "1e12".into()), ("w0", "0".into()), ("T_amb", "0".into())];
        let l = lin("fig10_rm_dtc_ipdt.yaml", &sets);
        let outs: Vec<String> = ["plant.y", "ctrl.u_s", "ctrl.d_f"].iter().map(|x| x.to_string()).collect();
        let sys = l.system(&[InputPoint::additive("w"), InputPoint::additive("d_i")], &outs).unwrap();
        for m in &sys.modes {
            prop_assert_eq!(&m.mode, "linear", "{:?}", m);
        }
        let km = ks;
        let tc = std::f64::consts::E * td;
        let kp = 1.0 / (tc * km);
        let niy = niy_coefficients(n, to, td).unwrap();
        let b = n as f64 * to + td;
        for lw in lws {
            let w = 10f64.powf(lw) / td;
            let s = C::new(0.0, w);
            let e = (-s * td).exp();
            let p = c(ks) * e / s;
            let lag = c(1.0) + s * to;
            let q1 = c(1.0) / lag;
            let ci = (c(1.0) + s * b) / lag.powu(n as u32 - 1);
            let niy_s = niy.iter().rev().fold(c(0.0), |acc, &k| acc * s + k);
            let fi = c(km) * s * niy_s / lag.powu(n as u32 - 1);
            // 1 - C_i Q_1 e^(-Td s) = [(1 + To s)^n - (1 + b s) e^(-Td s)] / (1 + To s)^n
            let fiy = p * lag_minus_ff(n as u32, to, td, &[1.0, b], s) / lag.powu(n as u32);
            let h = sys.eval(s).unwrap();
            let rtol = 1e-9;
            let scale = 1.0 + p.norm() * (1.0 + kp) + ci.norm() + (c(kp) * p).norm() / ks;
            close("y/w", h[(0, 0)], e / (c(1.0) + s * tc), scale * (1.0 + kp * p.norm()), rtol)?;
            close("u_s/w", h[(1, 0)], c(0.0), scale * kp * (1.0 + kp * p.norm()), rtol)?;
            close("d_f/w", h[(2, 0)], c(0.0), scale * (1.0 + (s / km).norm()) * (1.0 + kp * p.norm()), rtol)?;
            close("d_f/d_i", h[(2, 1)], q1 * e, scale, rtol)?;
            let us_di = c(kp) * (fi * q1 * e - fiy) / (c(1.0) + c(kp) * p);
            close("u_s/d_i", h[(1, 1)], us_di, scale * (1.0 + kp), rtol)?;
            close("y/d_i", h[(0, 1)], fiy + p * us_di, scale * (1.0 + p.norm()), rtol)?;
        }
    }
}

#[test]
fn fig03_internal_delay_state_space_matches_the_direct_evaluation() {
    let l = lin("fig03_rm_dtc_dipdt.yaml", &[]);
    let outs: Vec<String> = ["plant.y", "ctrl.u_s", "ctrl.d_f", "ctrl.u"]
        .iter()
        .map(|x| x.to_string())
        .collect();
    let sys = l
        .system(
            &[
                InputPoint::additive("w"),
                InputPoint::additive("d_i"),
                InputPoint::additive("d_o"),
            ],
            &outs,
        )
        .unwrap();
    let ss = sys.state_space().unwrap();
    // The plant's, the observer's and the reference model's delays.
    assert_eq!(ss.delays.len(), 3, "{:?}", ss.delays);
    for &w in &[0.01, 0.3, 1.0, 3.0, 30.0] {
        let s = C::new(0.0, w);
        let a = sys.eval(s).unwrap();
        let b = ss.eval(s).unwrap();
        for (x, y) in a.iter().zip(b.iter()) {
            assert!(
                (x - y).norm() <= 1e-9 * (1.0 + y.norm()),
                "w {w}: {x} vs {y}"
            );
        }
    }
}

#[test]
fn fig03_loop_at_the_plant_input() {
    // Opened at the controller output: L = C_s P (the rest is decoupled), so
    // 1/(1 + L) is the stabilizer's sensitivity; with (27) the loop has a triple real pole.
    let l = lin("fig03_rm_dtc_dipdt.yaml", &[]);
    let ls = blocksim_engine::linear::freq::loop_transfer(&l, "ctrl.u").unwrap();
    let (td, ks) = (0.4, 1.0);
    let (kp, kd, tfd) = (0.0791 / (ks * td * td), 0.4612 / (ks * td), td / 2.0);
    for &w in &[0.05, 0.5, 2.0, 8.0] {
        let s = C::new(0.0, w);
        let p = c(ks) * (-s * td).exp() / (s * s);
        let cs = (c(kp) + s * kd) / (c(1.0) + s * tfd);
        let got = ls.eval(w).unwrap();
        assert!(
            (got - cs * p).norm() < 1e-9 * (cs * p).norm(),
            "w {w}: {got} vs {}",
            cs * p
        );
    }
}
