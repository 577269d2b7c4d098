//! Linear analysis of the TOM1A blocks (`tom1a_model`, `tom1a`) and of the rig diagrams
//! `diagrams/fig10_tom1a.yaml`, `diagrams/fig15_tom1a.yaml`.
//!
//! # The closed forms
//!
//! From the equations of `hw/src/model.rs` with its documented constants (`Ks = 0.01`,
//! `a0 = 0.0475`, `a_fan = 0.05`, `Td = 0.3`, `Kc = 0.02`, `Tc = 250`, `n_max = 6000`,
//! `T_fan = 0.5`, `kb = 0.6`, `kl = 0.4`, `L_amb = 2`, `T_L = 0.05`, `Ta = 25`):
//!
//! ```text
//! θ1' = Ks·u_d − a(n)·θ1,  a(n) = a0 + a_fan·n/n_max,  θ2' = (Kc·u_d − θ2)/Tc,
//! n' = (n_max·fan/100 − n)/T_fan,  L' = (L_amb + kb·bulb + kl·led − L)/T_L,
//! T = Ta + θ1 + θ2,  u_d(t) = bulb(t − Td)
//! ```
//!
//! linearized by hand at `(θ1*, n*)` with `a* = a(n*)` (the inputs inside their limits):
//!
//! ```text
//! T/bulb        = e^(−Td s)·(Ks/(s + a*) + Kc/(1 + Tc s))
//! T/fan         = −(a_fan·θ1*/100) / ((1 + T_fan s)(s + a*))
//! light/bulb    = kb/(1 + T_L s),   light/led = kl/(1 + T_L s)
//! fan_speed/fan = (n_max/100)/(1 + T_fan s)
//! T/led = light/fan = fan_speed/bulb = fan_speed/led = 0
//! ```
//!
//! At rest at an initial temperature `T0` (the model's `initial_temperature`), `n* = 0`,
//! `a* = a0` and `θ1* = (T0 − Ta)·(Ks/a0)/(Ks/a0 + Kc)`. After a run with the fan held at
//! `f` %, `n* = 60 f` once `e^(−t/T_fan)` has died out (`e^(−200)` at 100 s): `a* = a0 + a_fan
//! f/100`, 0.05 at the rig diagrams' 5 % (their plain twins' `a`).
//!
//! The rig diagrams against their plain twins (`fig10_rm_dtc_ipdt.yaml`,
//! `fig15_dipdt_integrator_limited.yaml`, plant `Ks e^(−Td s)/(s + a)`): opened at the plant
//! output, `L = −P·C` with the same controller `C`, so
//! `L_rig = L_plain·(1 + Kc (s + a)/(Ks (1 + Tc s)))` exactly when `a = a*`.
//!
//! Tolerances: 1e-9 relative on responses (the engine's evaluation is exact to rounding, a few
//! 1e-14 here); margins to what the root finders resolve.

mod support;

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::Command;

use blocksim_engine::block::{Block, InternalDelay, LinearModel, ModelState, Ports};
use blocksim_engine::compile::compile_file;
use blocksim_engine::linear::freq::Complex;
use blocksim_engine::linear::{self, InputPoint, LinearError, Linearization};
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind};
use serde_json::Value as Json;

type C = Complex<f64>;

// The model's documented constants (hw/src/model.rs, `ModelParams::default`).
const KS: f64 = 0.01;
const A0: f64 = 0.0475;
const A_FAN: f64 = 0.05;
const TD: f64 = 0.3;
const KC: f64 = 0.02;
const TC: f64 = 250.0;
const N_MAX: f64 = 6000.0;
const T_FAN: f64 = 0.5;
const KB: f64 = 0.6;
const KL: f64 = 0.4;
const L_AMB: f64 = 2.0;
const T_L: f64 = 0.05;
const TA: f64 = 25.0;

const OMEGAS: [f64; 8] = [1e-3, 1e-2, 0.1, 0.5, 1.0, 3.0, 10.0, 100.0];

fn c(v: f64) -> C {
    C::new(v, 0.0)
}

fn jw(w: f64) -> C {
    C::new(0.0, w)
}

/// `T/bulb` without the dead time.
fn bulb_rational(a: f64, s: C) -> C {
    c(KS) / (s + a) + c(KC) / (c(1.0) + s * TC)
}

fn t_bulb(a: f64, s: C) -> C {
    (-s * TD).exp() * bulb_rational(a, s)
}

fn t_fan(a: f64, theta1: f64, s: C) -> C {
    c(-A_FAN * theta1 / 100.0) / ((c(1.0) + s * T_FAN) * (s + a))
}

fn lag(k: f64, tau: f64, s: C) -> C {
    c(k) / (c(1.0) + s * tau)
}

/// `θ1*` at rest at `t0` °C.
fn theta1_at_rest(t0: f64) -> f64 {
    let fast = KS / A0;
    (t0 - TA) * fast / (fast + KC)
}

/// `|got - exact| <= rtol |exact| + abs`.
fn assert_close(what: &str, got: C, exact: C, rtol: f64, abs: f64) {
    let err = (got - exact).norm();
    assert!(
        err <= rtol * exact.norm() + abs,
        "{what}: {got} vs {exact} (error {err:e}, relative {:e})",
        err / exact.norm()
    );
}

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn lin(path: &Path, at: Option<f64>) -> Linearization {
    let mut m = compile_file(path, &[], &blocksim::registry()).unwrap_or_else(|e| panic!("{e}"));
    let op = match at {
        None => linear::initial_operating_point(&mut m),
        Some(t) => linear::operating_point_at(&mut m, t),
    }
    .unwrap_or_else(|e| panic!("{e}"));
    Linearization::new(&m, &op).unwrap_or_else(|e| panic!("{e}"))
}

/// A diagram with one TOM1A block `plant` of `kind` (extra fields `fields`) fed by constants.
fn plant_diagram(kind: &str, fields: &str, bulb: f64, fan: f64, led: f64) -> String {
    format!(
        "name: {kind} alone
simulation: {{stop: 200, solver: rk4, step: 0.01}}
blocks:
  bulb: {{type: constant, value: {bulb}}}
  fan:  {{type: constant, value: {fan}}}
  led:  {{type: constant, value: {led}}}
  plant: {{type: {kind}, sample_time: 0.01, noise: false, {fields} in: {{bulb: bulb, fan: fan, led: led}}}}
record: [plant.temperature, plant.light, plant.fan_speed]
"
    )
}

const OUTS: [&str; 3] = ["plant.temperature", "plant.light", "plant.fan_speed"];

/// The 3 x 3 responses (outputs temperature, light, fan_speed; inputs bulb, fan, led) at `w`.
fn responses(l: &Linearization, w: f64) -> [[C; 3]; 3] {
    let outs: Vec<String> = OUTS.iter().map(|s| s.to_string()).collect();
    let sys = l
        .system(
            &[
                InputPoint::additive("bulb"),
                InputPoint::additive("fan"),
                InputPoint::additive("led"),
            ],
            &outs,
        )
        .unwrap_or_else(|e| panic!("{e}"));
    let h = sys.eval_omega(w).unwrap();
    let mut out = [[c(0.0); 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().enumerate() {
            *v = h[(r, k)];
        }
    }
    out
}

/// The closed forms of the module docs, same layout as [`responses`].
fn closed_forms(a: f64, theta1: f64, s: C) -> [[C; 3]; 3] {
    [
        [t_bulb(a, s), t_fan(a, theta1, s), c(0.0)],
        [lag(KB, T_L, s), c(0.0), lag(KL, T_L, s)],
        [c(0.0), lag(N_MAX / 100.0, T_FAN, s), c(0.0)],
    ]
}

fn check_all(what: &str, l: &Linearization, a: f64, theta1: f64) {
    for w in OMEGAS {
        let got = responses(l, w);
        let exact = closed_forms(a, theta1, jw(w));
        for r in 0..3 {
            for k in 0..3 {
                assert_close(
                    &format!("{what}: {} / input {k} at ω = {w}", OUTS[r]),
                    got[r][k],
                    exact[r][k],
                    1e-9,
                    1e-15,
                );
            }
        }
        // The dead time is the exact lag ωTd: removing it leaves the rational part.
        let undelayed = got[0][0] * (jw(w) * TD).exp();
        assert_close(
            &format!("{what}: T/bulb e^(jωTd) at ω = {w}"),
            undelayed,
            bulb_rational(a, jw(w)),
            1e-9,
            0.0,
        );
    }
}

#[test]
fn tom1a_model_at_rest_is_the_closed_form_of_its_physics() {
    let path = support::write(
        "tom1a_model.yaml",
        &plant_diagram("tom1a_model", "initial_temperature: 31,", 30.0, 5.0, 10.0),
    );
    let l = lin(&path, None);
    check_all("tom1a_model at rest at 31 °C", &l, A0, theta1_at_rest(31.0));
    let sys = l
        .system(&[InputPoint::additive("bulb")], &[OUTS[0].to_string()])
        .unwrap();
    assert_eq!(
        sys.states,
        [
            "plant[theta1]",
            "plant[theta2]",
            "plant[fan_rpm]",
            "plant[light]"
        ]
    );
    assert_eq!(sys.delays.len(), 1);
    assert_eq!(sys.delays[0].delay, TD);
    assert_eq!(sys.modes.len(), 1);
    assert_eq!(
        sys.modes[0].mode,
        "physics model; bulb linear, fan linear, led linear"
    );
}

#[test]
fn tom1a_model_after_a_run_to_its_operating_point() {
    // 100 s with the fan at 5 %: n* = 300 rpm (to e^(-200)), a* = a0 + a_fan/20 = 0.05.
    let path = support::write(
        "tom1a_model.yaml",
        &plant_diagram("tom1a_model", "", 30.0, 5.0, 10.0),
    );
    let l = lin(&path, Some(100.0));
    let sys = l
        .system(&[InputPoint::additive("bulb")], &[OUTS[0].to_string()])
        .unwrap();
    let rpm = sys.state_values[2];
    assert!((rpm - 300.0).abs() < 1e-9, "n* = {rpm}");
    // θ1* is where the run got (no closed form for the trajectory); the slope is closed form.
    let theta1 = sys.state_values[0];
    assert!(theta1 > 1.0 && theta1 < 6.0, "θ1* = {theta1}");
    check_all(
        "tom1a_model at t = 100 s",
        &l,
        A0 + A_FAN * 5.0 / 100.0,
        theta1,
    );
}

#[test]
fn tom1a_sim_block_is_linearized_through_the_same_physics_and_its_limits() {
    // The `tom1a` block (sim backend) at rest: the same model as `tom1a_model`.
    let path = support::write(
        "tom1a.yaml",
        &plant_diagram(
            "tom1a",
            "backend: sim, initial_temperature: 35,",
            20.0,
            5.0,
            10.0,
        ),
    );
    let l = lin(&path, None);
    check_all("tom1a (sim) at rest at 35 °C", &l, A0, theta1_at_rest(35.0));
    // Commands clamped to `limits` [0, 80]: bulb 90 above (slope 0), fan 80 on the limit
    // (inside, slope 1), led -1 below (slope 0).
    let path = support::write(
        "tom1a_limits.yaml",
        &plant_diagram(
            "tom1a",
            "backend: sim, limits: [0, 80], safe_fan: 80,",
            90.0,
            80.0,
            -1.0,
        ),
    );
    let l = lin(&path, None);
    for w in [0.01, 1.0, 10.0] {
        let s = jw(w);
        let got = responses(&l, w);
        let exact = [
            [c(0.0), c(0.0), c(0.0)], // at rest, θ1* = 0: the fan cools nothing
            [c(0.0), c(0.0), c(0.0)],
            [c(0.0), lag(N_MAX / 100.0, T_FAN, s), c(0.0)],
        ];
        for r in 0..3 {
            for k in 0..3 {
                assert_close(
                    &format!("limits {r} {k}"),
                    got[r][k],
                    exact[r][k],
                    1e-9,
                    0.0,
                );
            }
        }
    }
    let sys = l
        .system(&[InputPoint::additive("fan")], &[OUTS[2].to_string()])
        .unwrap();
    assert_eq!(
        sys.modes[0].mode,
        "physics model of the virtual rig (sim backend); bulb at upper limit, fan linear, led at lower limit"
    );
    // The model's own [0, 100] after wide limits: bulb 120 is at the model's upper limit.
    let path = support::write(
        "tom1a_wide.yaml",
        &plant_diagram(
            "tom1a",
            "backend: sim, limits: [-50, 150],",
            120.0,
            5.0,
            0.0,
        ),
    );
    let l = lin(&path, None);
    assert_close(
        "bulb beyond 100 %",
        responses(&l, 1.0)[0][0],
        c(0.0),
        0.0,
        0.0,
    );
}

fn blocksim(args: &[&str], cwd: &Path) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn ok(args: &[&str], cwd: &Path) -> (String, String) {
    let (ok, out, err) = blocksim(args, cwd);
    assert!(ok, "blocksim {args:?} failed: {err}");
    (out, err)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

#[test]
fn the_dead_time_is_an_exact_lag_through_the_cli() {
    let path = support::write(
        "tom1a_model.yaml",
        &plant_diagram("tom1a_model", "initial_temperature: 31,", 30.0, 5.0, 10.0),
    );
    let dir = path.parent().unwrap();
    let p = path.to_str().unwrap();
    let (out, err) = ok(
        &[
            "freq",
            p,
            "--from",
            "bulb",
            "--to",
            "plant.temperature",
            "--omega-range",
            "1e-3:100:3000",
        ],
        dir,
    );
    assert!(
        err.contains("block `plant` (tom1a_model) is linearized in mode `physics model;"),
        "{err}"
    );
    let (h, rows) = support::parse_csv(&out);
    let (re, im, ph) = (
        column(&h, "plant.temperature_re"),
        column(&h, "plant.temperature_im"),
        column(&h, "plant.temperature_phase_deg"),
    );
    assert_eq!(rows.len(), 3000);
    for row in &rows {
        let w = row[0];
        assert_close(
            &format!("CLI T/bulb at ω = {w}"),
            C::new(row[re], row[im]),
            t_bulb(A0, jw(w)),
            1e-9,
            1e-15,
        );
    }
    // Unwrapped along the grid, the phase at ω = 100 is the rational part's (in (-90°, 0°))
    // minus ωTd = 30 rad, about 4.8 turns: no Padé approximant has that.
    let last = rows.last().unwrap();
    let exact = bulb_rational(A0, jw(100.0)).arg().to_degrees() - (100.0 * TD).to_degrees();
    assert!(
        ((last[ph] - exact) / exact).abs() < 1e-9,
        "{} vs {exact}",
        last[ph]
    );
}

/// A complex matrix from a JSON list of real rows.
fn matrix(v: &Json) -> Vec<Vec<C>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|row| {
            row.as_array()
                .unwrap()
                .iter()
                .map(|x| c(x.as_f64().unwrap()))
                .collect()
        })
        .collect()
}

/// Solve `m x = rhs` (columns of `rhs`) by Gaussian elimination with partial pivoting.
fn solve(mut m: Vec<Vec<C>>, mut rhs: Vec<Vec<C>>) -> Vec<Vec<C>> {
    let n = m.len();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| m[i][k].norm().partial_cmp(&m[j][k].norm()).unwrap())
            .unwrap();
        m.swap(k, p);
        rhs.swap(k, p);
        let (pivot_row, pivot_rhs) = (m[k].clone(), rhs[k].clone());
        for (row, r) in m.iter_mut().zip(rhs.iter_mut()).skip(k + 1) {
            let f = row[k] / pivot_row[k];
            for (x, p) in row.iter_mut().zip(&pivot_row).skip(k) {
                *x -= f * p;
            }
            for (x, p) in r.iter_mut().zip(&pivot_rhs) {
                *x -= f * p;
            }
        }
    }
    for k in (0..n).rev() {
        for j in 0..rhs[0].len() {
            let mut v = rhs[k][j];
            for i in k + 1..n {
                v -= m[k][i] * rhs[i][j];
            }
            rhs[k][j] = v / m[k][k];
        }
    }
    rhs
}

fn mul(a: &[Vec<C>], b: &[Vec<C>]) -> Vec<Vec<C>> {
    a.iter()
        .map(|row| {
            (0..b[0].len())
                .map(|j| row.iter().zip(b).map(|(x, brow)| x * brow[j]).sum())
                .collect()
        })
        .collect()
}

/// `G(s) = H11 + H12 Δ (I − H22 Δ)^-1 H21` from a `blocksim linearize` JSON document
/// (docs/linearize-format.md), evaluated independently of the engine.
fn json_response(doc: &Json, s: C) -> Vec<Vec<C>> {
    let (a, b, cm, d) = (
        matrix(&doc["a"]),
        matrix(&doc["b"]),
        matrix(&doc["c"]),
        matrix(&doc["d"]),
    );
    let nw = doc["inputs"].as_array().unwrap().len();
    let ny = doc["outputs"].as_array().unwrap().len();
    let delays: Vec<f64> = doc["delays"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["delay"].as_f64().unwrap())
        .collect();
    let nd = delays.len();
    let mut si_a: Vec<Vec<C>> = a.iter().map(|r| r.iter().map(|v| -v).collect()).collect();
    for (i, row) in si_a.iter_mut().enumerate() {
        row[i] += s;
    }
    let x = solve(si_a, b);
    let mut h = mul(&cm, &x);
    for (hr, dr) in h.iter_mut().zip(&d) {
        for (hv, dv) in hr.iter_mut().zip(dr) {
            *hv += dv;
        }
    }
    if nd == 0 {
        return h;
    }
    let e: Vec<C> = delays.iter().map(|&t| (-s * t).exp()).collect();
    // (I − H22 Δ) q = H21, G = H11 + H12 Δ q
    let m: Vec<Vec<C>> = (0..nd)
        .map(|i| {
            (0..nd)
                .map(|j| c(if i == j { 1.0 } else { 0.0 }) - h[ny + i][nw + j] * e[j])
                .collect()
        })
        .collect();
    let h21: Vec<Vec<C>> = (0..nd).map(|i| h[ny + i][..nw].to_vec()).collect();
    let q = solve(m, h21);
    (0..ny)
        .map(|r| {
            (0..nw)
                .map(|k| h[r][k] + (0..nd).map(|j| h[r][nw + j] * e[j] * q[j][k]).sum::<C>())
                .collect()
        })
        .collect()
}

#[test]
fn linearize_writes_the_physics_in_internal_delay_form() {
    let path = support::write(
        "tom1a_model.yaml",
        &plant_diagram("tom1a_model", "initial_temperature: 31,", 30.0, 5.0, 10.0),
    );
    let dir = path.parent().unwrap();
    let p = path.to_str().unwrap();
    let (out, err) = ok(
        &[
            "linearize",
            p,
            "--inputs",
            "bulb,fan,led",
            "--outputs",
            "plant.temperature,plant.light,plant.fan_speed",
        ],
        dir,
    );
    assert!(
        err.contains("4 states, 3 inputs, 3 outputs, 1 internal delays"),
        "{err}"
    );
    let doc: Json = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["format"], "blocksim-linearization");
    assert_eq!(
        doc["states"],
        serde_json::json!([
            "plant[theta1]",
            "plant[theta2]",
            "plant[fan_rpm]",
            "plant[light]"
        ])
    );
    assert_eq!(
        doc["delays"],
        serde_json::json!([{"block": "plant", "delay": 0.3, "input": "plant:bulb_applied", "output": "plant:bulb_delayed"}])
    );
    let th1 = theta1_at_rest(31.0);
    let x: Vec<f64> = doc["operating_point"]["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let th2 = 6.0 - th1;
    for (got, want) in x.iter().zip([th1, th2, 0.0, L_AMB]) {
        assert!((got - want).abs() <= 1e-12 * want.abs(), "{x:?}");
    }
    // The matrices, entry by entry (module docs; n* = 0 so a* = a0).
    let a = matrix(&doc["a"]);
    let want_a = [
        [-A0, 0.0, -A_FAN / N_MAX * th1, 0.0],
        [0.0, -1.0 / TC, 0.0, 0.0],
        [0.0, 0.0, -1.0 / T_FAN, 0.0],
        [0.0, 0.0, 0.0, -1.0 / T_L],
    ];
    for i in 0..4 {
        for j in 0..4 {
            assert_close(
                &format!("a[{i}][{j}]"),
                a[i][j],
                c(want_a[i][j]),
                1e-12,
                0.0,
            );
        }
    }
    // b: columns bulb, fan, led, then the delay output (the delayed bulb).
    let b = matrix(&doc["b"]);
    let want_b = [
        [0.0, 0.0, 0.0, KS],
        [0.0, 0.0, 0.0, KC / TC],
        [0.0, N_MAX / 100.0 / T_FAN, 0.0, 0.0],
        [KB / T_L, 0.0, KL / T_L, 0.0],
    ];
    for i in 0..4 {
        for j in 0..4 {
            assert_close(
                &format!("b[{i}][{j}]"),
                b[i][j],
                c(want_b[i][j]),
                1e-12,
                0.0,
            );
        }
    }
    // d: the delay's input row is the applied bulb.
    let d = matrix(&doc["d"]);
    assert_eq!(d[3], [c(1.0), c(0.0), c(0.0), c(0.0)]);
    for w in OMEGAS {
        let g = json_response(&doc, jw(w));
        let exact = closed_forms(A0, th1, jw(w));
        for r in 0..3 {
            for k in 0..3 {
                assert_close(
                    &format!("JSON G[{r}][{k}] at ω = {w}"),
                    g[r][k],
                    exact[r][k],
                    1e-9,
                    1e-15,
                );
            }
        }
    }
    // --pade replaces the internal delay too (named after its output), approximately.
    let (out, _) = ok(
        &[
            "linearize",
            p,
            "--inputs",
            "bulb",
            "--outputs",
            "plant.temperature",
            "--pade",
            "6",
        ],
        dir,
    );
    let doc: Json = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["delays"], serde_json::json!([]));
    assert_eq!(doc["states"][4], "pade:plant:bulb_delayed[0]");
    // [6/6] at ωTd = 0.03: error ~ (ωTd)^13, far below rounding.
    let g = json_response(&doc, jw(0.1));
    assert_close("Padé at ω = 0.1", g[0][0], t_bulb(A0, jw(0.1)), 1e-9, 0.0);
}

/// The rig diagram `name` (in `diagrams/`) with its backend replaced by `backend` and its run
/// log sent to `log`, written to `dir`; subsystem files by absolute path.
fn rig_variant(name: &str, backend: &str, dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo("diagrams").join(name)).unwrap();
    let lib = repo("diagrams/lib");
    let text = text
        .replace("backend: sim", &format!("backend: {backend}"))
        .replace("file: lib/", &format!("file: {}/", lib.display()));
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn analysis_never_opens_the_serial_port_or_the_tcp_connection() {
    let dir = support::temp_dir();
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    listener.set_nonblocking(true).unwrap();
    let tcp = format!("tcp:{}", listener.local_addr().unwrap());
    let serial = "serial:/dev/blocksim-no-such-port";
    let sim = rig_variant("fig10_tom1a.yaml", "sim", &dir);
    let sim = sim.to_str().unwrap();
    let (reference, _) = ok(
        &[
            "freq",
            sim,
            "--loop",
            "y",
            "--omega-range",
            "0.1:10:50",
            "--at",
            "2",
            "--json",
        ],
        &dir,
    );
    let peaks = |text: &str| -> (Json, Json) {
        let doc: Json = serde_json::from_str(text).unwrap();
        (doc["ms"].clone(), doc["mt"].clone())
    };
    for backend in [serial, tcp.as_str()] {
        let sub = dir.join(if backend == serial { "serial" } else { "tcp" });
        std::fs::create_dir_all(&sub).unwrap();
        let path = rig_variant("fig10_tom1a.yaml", backend, &sub);
        let p = path.to_str().unwrap();
        // A run would open it (the serial one fails at once, naming the port).
        if backend == serial {
            let (ok_run, _, err) = blocksim(&["run", p, "--stop", "0.1", "--out", "x.csv"], &sub);
            assert!(!ok_run && err.contains("blocksim-no-such-port"), "{err}");
            std::fs::remove_file(sub.join("tom1a_fig10.log")).ok();
        }
        let (out, err) = ok(
            &[
                "freq",
                p,
                "--loop",
                "y",
                "--omega-range",
                "0.1:10:50",
                "--at",
                "2",
                "--json",
            ],
            &sub,
        );
        assert!(
            err.contains(&format!("physics model of the virtual rig; the {backend}"))
                && err.contains("backend is not opened"),
            "{err}"
        );
        assert_eq!(
            peaks(&out),
            peaks(&reference),
            "{backend}: the same model as `sim`"
        );
        ok(&["linearize", p, "--at", "1"], &sub);
        ok(
            &["freq", p, "--from", "w", "--to", "y", "--omega", "1"],
            &sub,
        );
        assert!(
            !sub.join("tom1a_fig10.log").exists(),
            "{backend}: an analysis writes no run log"
        );
    }
    match listener.accept() {
        Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
        other => panic!("the analysis connected to the TCP rig: {other:?}"),
    }
}

/// `L(jω)` of `freq --loop NAME` from its `--out` CSV.
fn loop_values(
    file: &str,
    name: &str,
    omegas: &str,
    sets: &[&str],
    at: Option<&str>,
) -> Vec<(f64, C)> {
    let dir = support::temp_dir();
    let out = dir.join("loop.csv");
    let mut args = vec![
        "freq",
        file,
        "--loop",
        name,
        "--omega",
        omegas,
        "--out",
        out.to_str().unwrap(),
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    if let Some(t) = at {
        args.extend(["--at", t]);
    }
    let (_, err) = ok(&args, &dir);
    assert!(
        !err.contains("at upper limit") && !err.contains("at lower limit"),
        "{err}"
    );
    let (h, rows) = support::parse_csv(&std::fs::read_to_string(out).unwrap());
    let (re, im) = (column(&h, "L_re"), column(&h, "L_im"));
    rows.iter().map(|r| (r[0], C::new(r[re], r[im]))).collect()
}

/// `P_rig/P_plain` at `a` (module docs).
fn plant_ratio(a: f64, s: C) -> C {
    c(1.0) + c(KC) * (s + a) / (c(KS) * (c(1.0) + s * TC))
}

fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| (lo.ln() + (hi.ln() - lo.ln()) * k as f64 / (n - 1) as f64).exp())
        .collect()
}

fn list(w: &[f64]) -> String {
    w.iter()
        .map(|v| format!("{v:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// The rig loop opened at `y` against the plain twin's opened at `plant.y`, times the plant
/// ratio: on a grid, and at the rig's own crossovers and peaks.
fn check_loop_against_plain(rig: &str, plain: &str, plain_sets: &[&str], at: Option<&str>, a: f64) {
    let rig_path = repo("diagrams").join(rig);
    let plain_path = repo("diagrams").join(plain);
    let (rig_p, plain_p) = (rig_path.to_str().unwrap(), plain_path.to_str().unwrap());
    let ws = grid(1e-3, 1e3, 200);
    let l_rig = loop_values(rig_p, "y", &list(&ws), &[], at);
    let l_plain = loop_values(plain_p, "plant.y", &list(&ws), plain_sets, at);
    for ((w, lr), (_, lp)) in l_rig.iter().zip(&l_plain) {
        assert_close(
            &format!("{rig}: L at ω = {w}"),
            *lr,
            lp * plant_ratio(a, jw(*w)),
            1e-9,
            1e-15,
        );
    }
    // The measures the CLI reports for the rig, reproduced from the plain loop.
    let dir = support::temp_dir();
    let mut args = vec![
        "freq",
        rig_p,
        "--loop",
        "y",
        "--omega-range",
        "1e-3:1e3:4000",
        "--json",
    ];
    if let Some(t) = at {
        args.extend(["--at", t]);
    }
    let (out, _) = ok(&args, &dir);
    let m: Json = serde_json::from_str(&out).unwrap();
    let f = |v: &Json| v.as_f64().unwrap();
    let (wc, pm) = (f(&m["phase_margin"]["omega"]), f(&m["phase_margin"]["deg"]));
    let (wp, gm) = (f(&m["gain_margin"]["omega"]), f(&m["gain_margin"]["db"]));
    let (ws_, ms) = (f(&m["ms"]["omega"]), f(&m["ms"]["value"]));
    let (wt, mt) = (f(&m["mt"]["omega"]), f(&m["mt"]["value"]));
    let mut at_points = [wc, wp, ws_, wt];
    at_points.sort_by(|x, y| x.partial_cmp(y).unwrap());
    let l = loop_values(plain_p, "plant.y", &list(&at_points), plain_sets, at);
    let pred = |w: f64| {
        let (_, lp) = l.iter().find(|(x, _)| *x == w).unwrap();
        lp * plant_ratio(a, jw(w))
    };
    let lc = pred(wc);
    assert!(
        (lc.norm() - 1.0).abs() < 1e-8,
        "{rig}: |L(ωc)| = {}",
        lc.norm()
    );
    assert!(
        ((lc.arg().to_degrees() + 180.0) - pm).abs() < 1e-6,
        "{rig}: phase margin {pm} vs {}",
        lc.arg().to_degrees() + 180.0
    );
    let lp = pred(wp);
    assert!(
        lp.re < 0.0 && (lp.im / lp.norm()).abs() < 1e-8,
        "{rig}: L(ωp) = {lp}"
    );
    assert!(
        (-20.0 * lp.norm().log10() - gm).abs() < 1e-6,
        "{rig}: gain margin {gm} vs {}",
        -20.0 * lp.norm().log10()
    );
    let one = c(1.0);
    assert!(
        ((one / (one + pred(ws_))).norm() - ms).abs() < 1e-9 * ms,
        "{rig}: M_s"
    );
    assert!(
        ((pred(wt) / (one + pred(wt))).norm() - mt).abs() < 1e-9 * mt,
        "{rig}: M_t"
    );
    eprintln!(
        "{rig} (opened at y): phase margin {pm:.4}° at {wc:.6} rad/s, gain margin {gm:.4} dB at {wp:.6} rad/s, M_s {ms:.6} at {ws_:.6}, M_t {mt:.6} at {wt:.6}"
    );
}

#[test]
fn fig10_tom1a_loop_is_the_plain_fig10_loop_times_the_physics_ratio() {
    // At t = 100 s the fan has run at 5 % for 100 s: a* = 0.05, the plain twin's `a`; both
    // controllers' dynamic saturations are in their linear mode there (checked).
    check_loop_against_plain(
        "fig10_tom1a.yaml",
        "fig10_rm_dtc_ipdt.yaml",
        &[],
        Some("100"),
        A0 + A_FAN * 5.0 / 100.0,
    );
}

#[test]
fn fig15_tom1a_loop_is_the_plain_fig15_loop_times_the_physics_ratio() {
    // At the start the rig is at rest (fan stopped): a* = a0.
    check_loop_against_plain(
        "fig15_tom1a.yaml",
        "fig15_dipdt_integrator_limited.yaml",
        &["a=0.0475"],
        None,
        A0,
    );
}

#[test]
fn rig_diagrams_analyse_through_the_cli() {
    for (name, at) in [("fig10_tom1a.yaml", "100"), ("fig15_tom1a.yaml", "100")] {
        let dir = support::temp_dir();
        let path = repo("diagrams").join(name);
        let p = path.to_str().unwrap();
        for at in [None, Some(at)] {
            let with_at = |args: &[&str]| -> Vec<String> {
                let mut v: Vec<String> = args.iter().map(|s| s.to_string()).collect();
                if let Some(t) = at {
                    v.extend(["--at".to_string(), t.to_string()]);
                }
                v
            };
            let run = |args: Vec<String>| {
                let refs: Vec<&str> = args.iter().map(String::as_str).collect();
                ok(&refs, &dir)
            };
            let (out, err) = run(with_at(&[
                "freq", p, "--from", "w", "--to", "y,u,u_s", "--omega", "0.1,1,10",
            ]));
            assert!(
                err.contains("block `rig` (tom1a) is linearized in mode `physics model of the virtual rig (sim backend);"),
                "{name}: {err}"
            );
            assert_eq!(support::parse_csv(&out).1.len(), 3);
            let (out, err) = run(with_at(&["linearize", p]));
            assert!(err.contains("internal delays"), "{err}");
            let doc: Json = serde_json::from_str(&out).unwrap();
            assert!(
                doc["delays"].as_array().unwrap().contains(&serde_json::json!(
                    {"block": "rig", "delay": 0.3, "input": "rig:bulb_applied", "output": "rig:bulb_delayed"}
                )),
                "{name}: {}",
                doc["delays"]
            );
            assert!(doc["states"]
                .as_array()
                .unwrap()
                .contains(&serde_json::json!("rig[theta1]")));
            assert!(doc["modes"]
                .as_array()
                .unwrap()
                .iter()
                .any(|m| m["block"] == "rig" && m["type"] == "tom1a"));
            let (out, _) = run(with_at(&[
                "freq",
                p,
                "--loop",
                "y",
                "--omega-range",
                "1e-3:1e3:400",
                "--json",
            ]));
            let m: Json = serde_json::from_str(&out).unwrap();
            assert!(m["ms"]["value"].as_f64().unwrap() >= 1.0 - 1e-12, "{out}");
            let (_, _) = run(with_at(&[
                "freq",
                p,
                "--loop",
                "ctrl.u",
                "--omega-range",
                "1e-3:1e3:400",
            ]));
        }
        assert!(
            std::fs::read_dir(&dir).unwrap().next().is_none(),
            "{name}: an analysis leaves no file behind (no run log)"
        );
    }
}

// ---------------------------------------------------------------------------------------
// The general mechanism: a block whose linear model has a state and a delay of its own.

/// `y = K e^(-sD)/(1 + T s) u` with the delay inside the block's model, one extra state `x`,
/// no continuous state; `bad = 1` gives a `b` of the wrong size, `bad = 2` a negative delay.
struct LagWithDelay {
    k: f64,
    tau: f64,
    delay: f64,
    bad: f64,
}

impl Block for LagWithDelay {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_feedthrough(false)
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = 0.0;
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        // dx = (-x + z)/T, [y; v] = [K x; u], z = v(t - D).
        let mut b = vec![0.0, 1.0 / self.tau];
        if self.bad == 1.0 {
            b.push(0.0);
        }
        Some(LinearModel {
            a: vec![-1.0 / self.tau],
            b,
            c: vec![self.k, 0.0],
            d: vec![0.0, 0.0, 1.0, 0.0],
            mode: None,
            extra_states: vec![ModelState {
                name: "x".into(),
                value: 0.5,
            }],
            delays: vec![InternalDelay {
                delay: if self.bad == 2.0 { -1.0 } else { self.delay },
                input: "v".into(),
                output: "z".into(),
            }],
        })
    }
}

const LAG_PARAMS: [ParamDoc; 4] = [
    ParamDoc {
        name: "k",
        kind: ParamKind::Number,
        default: None,
        doc: "gain",
    },
    ParamDoc {
        name: "tau",
        kind: ParamKind::Number,
        default: None,
        doc: "time constant",
    },
    ParamDoc {
        name: "delay",
        kind: ParamKind::Number,
        default: None,
        doc: "internal delay",
    },
    ParamDoc {
        name: "bad",
        kind: ParamKind::Number,
        default: Some("0"),
        doc: "0, or 1 (wrong shape), 2 (negative delay)",
    },
];

fn build_lag(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(LagWithDelay {
        k: args.number("k")?,
        tau: args.number("tau")?,
        delay: args.number("delay")?,
        bad: args.number_or("bad", 0.0)?,
    }))
}

fn lag_lin(delay: f64, bad: f64, loop_gain: f64) -> Result<Linearization, LinearError> {
    let yaml = format!(
        "name: internal delay
simulation: {{stop: 1}}
blocks:
  r: {{type: constant, value: 0}}
  e: {{type: sum, signs: \"+-\", in: [r, fb]}}
  g: {{type: lag_with_delay, k: 2, tau: 0.5, delay: {delay}, bad: {bad}, in: [e]}}
  fb: {{type: gain, gain: {loop_gain}, in: [g]}}
record: [g]
"
    );
    let path = support::write("lag.yaml", &yaml);
    let mut registry = blocksim::registry();
    registry.register(BlockType {
        name: "lag_with_delay",
        summary: "test block",
        inputs: "u",
        outputs: "y",
        params: &LAG_PARAMS,
        build: build_lag,
    });
    let mut m = compile_file(&path, &[], &registry).unwrap_or_else(|e| panic!("{e}"));
    let op = linear::initial_operating_point(&mut m)?;
    Linearization::new(&m, &op)
}

#[test]
fn a_block_may_carry_its_own_states_and_delays() {
    // Closed loop y/r = G/(1 + k G), G = 2 e^(-sD)/(1 + 0.5 s).
    for (delay, kf) in [(0.7, 0.0), (0.7, 0.3), (0.0, 0.3)] {
        let l = lag_lin(delay, 0.0, kf).unwrap();
        let sys = l
            .system(&[InputPoint::additive("r")], &["g".into()])
            .unwrap();
        assert_eq!(sys.states, ["g[x]"]);
        assert_eq!(sys.state_values, [0.5]);
        assert_eq!(
            sys.delays.len(),
            usize::from(delay > 0.0),
            "a zero delay is a wire"
        );
        let ss = sys.state_space().unwrap();
        for w in [0.01, 0.3, 1.0, 4.0, 30.0] {
            let s = jw(w);
            let g = c(2.0) * (-s * delay).exp() / (c(1.0) + s * 0.5);
            let exact = g / (c(1.0) + g * kf);
            assert_close(
                "eval",
                sys.eval_omega(w).unwrap()[(0, 0)],
                exact,
                1e-12,
                0.0,
            );
            assert_close(
                "state space",
                ss.eval(s).unwrap()[(0, 0)],
                exact,
                1e-12,
                0.0,
            );
        }
        if delay > 0.0 {
            let json = ss.to_json();
            assert!(
                json.contains(
                    "{\"block\": \"g\", \"delay\": 0.7, \"input\": \"g:v\", \"output\": \"g:z\"}"
                ),
                "{json}"
            );
            let p = ss.pade(4).unwrap();
            assert_eq!(p.states[1], "pade:g:z[0]");
        }
    }
    for (bad, want) in [
        (1.0, "matrix `b` has 3 entries, expected 2 (1 states, 2 inputs, 2 outputs, counting 1 states of the block's own model and 1 internal delays)"),
        (2.0, "internal delay `v` -> `z` is -1 s: it must be finite and >= 0"),
    ] {
        let l = lag_lin(0.7, bad, 0.3).unwrap();
        let err = l
            .system(&[InputPoint::additive("r")], &["g".into()])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("block `g` (lag_with_delay): linear model at the operating point")
                && err.contains(want),
            "{err}"
        );
    }
}
