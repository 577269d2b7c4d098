//! Exact event timing (issue #12): landings that carry their causes, delayed images to any
//! depth in bounded memory, zero crossings between a step's own points. Every expected value
//! is a closed form derived in the comment above it; every run uses the default solver
//! settings unless the test says otherwise, and must end normally.

mod support;

use std::path::PathBuf;

use blocksim_engine::compile::compile_file;
use blocksim_engine::run::record::{MemoryRecorder, Recorder};
use blocksim_engine::run::sim::{simulate, RunStats};
use proptest::prelude::*;
use support::{compile, max_error, run};

/// The last recorded value of `name` (the row at `stop`).
fn last(rec: &MemoryRecorder, name: &str) -> f64 {
    *rec.column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .last()
        .expect("no rows")
}

/// `x` moved by `n` ulps (negative: down).
fn ulps(x: f64, n: i64) -> f64 {
    let mut v = x;
    for _ in 0..n.unsigned_abs() {
        v = if n > 0 { v.next_up() } else { v.next_down() };
    }
    v
}

/// The offsets the coincidence properties draw from: none, 1 and 2 ulps and 1e-13 and 1e-12
/// relative, either way. 1e-12 relative is the edge of the loop's "same time" window
/// (`delay::time_eps`), so a pattern whose closed form depends on the order of the two times
/// (the sample hit) draws only the earlier side there.
#[derive(Clone, Copy, Debug)]
enum Offset {
    Ulps(i64),
    Relative(f64),
}

const OFFSETS: [Offset; 9] = [
    Offset::Ulps(0),
    Offset::Ulps(1),
    Offset::Ulps(-1),
    Offset::Ulps(2),
    Offset::Ulps(-2),
    Offset::Relative(1e-13),
    Offset::Relative(-1e-13),
    Offset::Relative(1e-12),
    Offset::Relative(-1e-12),
];

fn shift(x: f64, off: Offset) -> f64 {
    match off {
        Offset::Ulps(n) => ulps(x, n),
        Offset::Relative(r) => x * (1.0 + r),
    }
}

/// A diagram whose `blocks:` are `first` then `second` or the other way round.
fn diagram(stop: f64, first: &str, second: &str, rest: &str, swap: bool, record: &str) -> String {
    let (a, b) = if swap {
        (second, first)
    } else {
        (first, second)
    };
    format!("simulation: {{stop: {stop:?}}}\nblocks:\n{a}{b}{rest}record: [{record}]\n")
}

/// The integral over [0, stop] of a unit step at `at`: (stop - at)+.
fn ramp(stop: f64, at: f64) -> f64 {
    (stop - at).max(0.0)
}

/// The integral over [0, stop] of a pulse of amplitude 1, period `p`, width 1/2, no phase delay:
/// each whole period contributes p/2; the part period r = stop - k p contributes min(r, p/2).
fn pulse_integral(stop: f64, p: f64) -> f64 {
    let k = (stop / p).floor();
    let r = stop - k * p;
    k * p / 2.0 + r.min(p / 2.0)
}

/// One coincidence pattern of issue #12: two causes of a landing whose nominal times agree,
/// their f64 times `off` apart. Returns (diagram, closed form of ∫ of the sum at stop).
fn pattern(kind: usize, base: f64, off: Offset, swap: bool) -> (String, f64) {
    let stop = base + 2.0;
    match kind {
        // (step, step): x = ∫ (H(t - a) + H(t - b)) = (stop - a) + (stop - b).
        0 => {
            let a = base;
            let b = shift(base, off);
            let yaml = diagram(
                stop,
                &format!("  a: {{type: step, time: {a:?}}}\n"),
                &format!("  b: {{type: step, time: {b:?}}}\n"),
                "  s: {type: sum, signs: \"++\", in: [a, b]}\n  x: {type: integrator, in: [s]}\n",
                swap,
                "s, x",
            );
            (yaml, ramp(stop, base) * 2.0)
        }
        // (step, delayed image): a step at t1 through a delay D lands at t1 + D (in f64 it may
        // not be the decimal sum), a second step at that sum moved by `off`:
        // x = (stop - t1 - D) + (stop - b).
        1 => {
            let (t1, d) = (0.1, base - 0.1);
            let b = shift(t1 + d, off);
            let yaml = diagram(
                stop,
                &format!("  a: {{type: step, time: {t1:?}}}\n  ad: {{type: transport_delay, delay: {d:?}, in: [a]}}\n"),
                &format!("  b: {{type: step, time: {b:?}}}\n"),
                "  s: {type: sum, signs: \"++\", in: [ad, b]}\n  x: {type: integrator, in: [s]}\n",
                swap,
                "s, x",
            );
            (yaml, ramp(stop, t1 + d) + ramp(stop, b))
        }
        // (pulse edge, step): a pulse of period p = base/3 has its 4th edge (the rise of pulse
        // 1... counted from 0: rise 0, fall 0, rise 1 at p, fall 1, rise 2 at 2p, ..., here the
        // rise at 3p) at 3p in f64; a step at that time moved by `off`:
        // x = ∫ pulse + (stop - 3p).
        2 => {
            let p = base / 3.0;
            let b = shift(3.0 * p, off);
            let yaml = diagram(
                stop,
                &format!("  a: {{type: pulse, period: {p:?}}}\n"),
                &format!("  b: {{type: step, time: {b:?}}}\n"),
                "  s: {type: sum, signs: \"++\", in: [a, b]}\n  x: {type: integrator, in: [s]}\n",
                swap,
                "s, x",
            );
            (yaml, pulse_integral(stop, p) + ramp(stop, b))
        }
        // (image, image): a step at 0.1 through D1 = base - 0.1 and a step at t2 through
        // D2 = 0.05, t2 chosen so that its image t2 + D2 is the first image moved by `off`:
        // x = (stop - 0.1 - D1) + (stop - t2 - D2).
        3 => {
            let (t1, d1, d2) = (0.1, base - 0.1, 0.05);
            let t2 = shift(t1 + d1, off) - d2;
            let yaml = diagram(
                stop,
                &format!("  a: {{type: step, time: {t1:?}}}\n  ad: {{type: transport_delay, delay: {d1:?}, in: [a]}}\n"),
                &format!("  b: {{type: step, time: {t2:?}}}\n  bd: {{type: transport_delay, delay: {d2:?}, in: [b]}}\n"),
                "  s: {type: sum, signs: \"++\", in: [ad, bd]}\n  x: {type: integrator, in: [s]}\n",
                swap,
                "s, x",
            );
            (yaml, ramp(stop, t1 + d1) + ramp(stop, t2 + d2))
        }
        // (sample hit, image): a zero-order hold of period ts = base/4 samples a step at t1
        // seen through a delay D = 4 ts - t1 (so the image is the 4th sample hit, moved by
        // `off`). Coincident times are one time: the hold samples the new value at 4 ts and
        // x = ∫ hold = stop - 4 ts.
        _ => {
            let ts = base / 4.0;
            let t1 = 0.05;
            let d = shift(4.0 * ts, off) - t1;
            let yaml = diagram(
                stop,
                &format!("  a: {{type: step, time: {t1:?}}}\n  ad: {{type: transport_delay, delay: {d:?}, in: [a]}}\n"),
                &format!("  zoh: {{type: zero_order_hold, sample_time: {ts:?}, in: [ad]}}\n"),
                "  x: {type: integrator, in: [zoh]}\n",
                swap,
                "zoh, x",
            );
            (yaml, ramp(stop, 4.0 * ts))
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    /// Landings carry their causes: whatever two coincident causes are, however far apart in
    /// rounding, and in either block order, every switch happens at its time. A lost switch
    /// costs the integral (stop - t) >= 2 - base; the tolerance is 10 rtol at the default
    /// rtol 1e-6, relative to the integral (at most 2 (stop - 0) < 30).
    #[test]
    fn coincident_causes_never_lose_a_switch(
        kind in 0usize..5,
        tenths in 3u32..40,
        off in 0usize..OFFSETS.len(),
        swap in proptest::bool::ANY,
    ) {
        let base = tenths as f64 / 10.0;
        let mut off = OFFSETS[off];
        if kind == 4 {
            if let Offset::Relative(r) = off {
                off = Offset::Relative(-r.abs());
            }
        }
        let (yaml, exact) = pattern(kind, base, off, swap);
        let mut model = compile(&yaml).unwrap_or_else(|e| panic!("{e}\n{yaml}"));
        let mut rec = MemoryRecorder::new();
        simulate(&mut model, &mut rec).unwrap_or_else(|e| panic!("{e}\n{yaml}"));
        let x = last(&rec, "x");
        let tol = 1e-5 * exact.abs().max(1.0);
        prop_assert!((x - exact).abs() <= tol, "x(stop) = {x}, exact {exact}\n{yaml}");
    }
}

/// Every pattern at every offset, both orders, at one base time where f64 rounding makes the
/// decimal sums differ (0.1 + 0.7 = 0.7999999999999999): the deterministic sweep behind the
/// property.
#[test]
fn coincident_causes_at_a_rounding_base_time() {
    for kind in 0..5 {
        for (i, &off) in OFFSETS.iter().enumerate() {
            if kind == 4 && matches!(off, Offset::Relative(r) if r > 0.0) {
                continue;
            }
            for swap in [false, true] {
                let (yaml, exact) = pattern(kind, 0.8, off, swap);
                let mut model = compile(&yaml).unwrap_or_else(|e| panic!("{e}\n{yaml}"));
                let mut rec = MemoryRecorder::new();
                simulate(&mut model, &mut rec)
                    .unwrap_or_else(|e| panic!("pattern {kind} offset {i}: {e}\n{yaml}"));
                let x = last(&rec, "x");
                assert!(
                    (x - exact).abs() <= 1e-5 * exact.abs().max(1.0),
                    "pattern {kind}, offset {off:?}, swap {swap}: x(stop) = {x}, exact {exact}\n{yaml}"
                );
            }
        }
    }
}

/// Issue #12, failure 1: two steps at 0.7999999999999999 and 0.8 into an integrator, in either
/// order: x(2) = (2 - 0.7999999999999999) + (2 - 0.8) = 2.4 (to 1e-15). Before, one of them
/// switched only at stop: x(2) = 1.2.
#[test]
fn two_steps_an_ulp_apart_into_an_integrator() {
    let a = 0.8f64.next_down();
    assert_eq!(format!("{a:?}"), "0.7999999999999999");
    for swap in [false, true] {
        let yaml = diagram(
            2.0,
            "  a: {type: step, time: 0.7999999999999999}\n",
            "  b: {type: step, time: 0.8}\n",
            "  s: {type: sum, signs: \"++\", in: [a, b]}\n  x: {type: integrator, in: [s]}\n",
            swap,
            "x",
        );
        let (rec, _) = run(&yaml);
        let x = last(&rec, "x");
        assert!((x - 2.4).abs() <= 1e-5 * 2.4, "swap {swap}: x(2) = {x}");
    }
}

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("diagrams")
        .join(name)
}

/// Issue #12, failure 1 on the shipped Fig. 3 at its own settings (rtol 1e-8, output_step
/// 0.01): `--set w_time=0.1 --set Td=0.7 --set Tm=0.7 --set di_time=0.8`. The reference
/// model's image w_time + Tm is 0.7999999999999999, the disturbance step is at 0.8.
///
/// Closed forms (tests/paper_fig03.rs, docs/paper.md, N1 and N2; nominal case Km = Ks, Tm = Td):
/// * N1: d_f = Di (1 - (1 + t'/To) e^(-t'/To)), t' = t - di_time - Td, whatever w does, until
///   the output disturbance at do_time = 20 (which d_f sees at once);
/// * N2: until the disturbance reaches y at di_time + Td = 1.5,
///   y = W (1 - (1 + t'/Tc) e^(-t'/Tc)), t' = t - w_time - Td.
///
/// With W = 1, Di = 0.5, Tc = To = 0.8. Tolerance 10 rtol relative to the largest signal d_f is
/// the difference of (u up to W/(Ks Tc^2) = 1.6), so 1e-7 * 1.6; y: 10 rtol * W. Before, d_i
/// switched at the next landing (1.4, the image of w through the second delay), 0.6 s late.
#[test]
fn fig03_disturbance_step_on_the_reference_model_image() {
    let sets = [
        ("w_time", "0.1"),
        ("Td", "0.7"),
        ("Tm", "0.7"),
        ("di_time", "0.8"),
    ]
    .map(|(k, v)| (k.to_string(), v.to_string()));
    let mut model = compile_file(
        &shipped("fig03_rm_dtc_dipdt.yaml"),
        &sets,
        &blocksim::registry(),
    )
    .unwrap();
    assert_eq!(model.options().rtol, 1e-8);
    let mut rec = MemoryRecorder::new();
    simulate(&mut model, &mut rec).unwrap();
    let dps = |t: f64, tc: f64| {
        if t <= 0.0 {
            0.0
        } else {
            1.0 - (1.0 + t / tc) * (-t / tc).exp()
        }
    };
    let e = max_error(&rec, "ctrl.d_f", 0.0, 19.99, |t| 0.5 * dps(t - 1.5, 0.8));
    assert!(e <= 1e-7 * 1.6, "d_f error {e:e}");
    let e = max_error(&rec, "plant.y", 0.0, 1.5, |t| dps(t - 0.8, 0.8));
    assert!(e <= 1e-7, "y error {e:e} on [0, 1.5]");
}

/// The neutral delay loop of issue #12, failure 2:
/// y(t) = H(t - 0.1) + 0.6 y(t - 0.3) + 0.3 y(t - 0.7), y = 0 before the start.
///
/// Closed form by the method of steps: in units of 0.1 s every jump of y sits at an integer
/// 1 + m, m = 3a + 7b, and y is a sum of delayed unit steps,
/// y(t) = Σ_{m : 1 + m <= 10 t} c[m], c[0] = 1, c[m] = 0.6 c[m - 3] + 0.3 c[m - 7]
/// (substitute the sum into the equation and compare the steps at 1 + m). y is piecewise
/// constant, so its integral is Σ c[m] (t - 0.1 (1 + m))+. y grows towards 1/(1 - 0.9) = 10.
/// Before, the run aborted at t = 1.9 ("step size below the resolution of f64", naming the
/// wrong block), and at t = 10 with delay_breakpoint_depth 16.
#[test]
fn neutral_delay_loop_to_t_20() {
    let yaml = "simulation: {stop: 20}\nblocks:\n  \
        h: {type: step, time: 0}\n  hd: {type: transport_delay, delay: 0.1, in: [h]}\n  \
        y: {type: sum, signs: \"+++\", in: [hd, g6, g3]}\n  \
        d3: {type: transport_delay, delay: 0.3, in: [y]}\n  \
        d7: {type: transport_delay, delay: 0.7, in: [y]}\n  \
        g6: {type: gain, gain: 0.6, in: [d3]}\n  g3: {type: gain, gain: 0.3, in: [d7]}\n  \
        iy: {type: integrator, in: [y]}\nrecord: [y, iy]\n";
    let (rec, stats) = run(yaml);
    let mut c = vec![0.0f64; 200];
    for m in 0..200 {
        c[m] = if m == 0 { 1.0 } else { 0.0 }
            + if m >= 3 { 0.6 * c[m - 3] } else { 0.0 }
            + if m >= 7 { 0.3 * c[m - 7] } else { 0.0 };
    }
    let y = |t: f64| -> f64 {
        (0..200)
            .filter(|&m| 0.1 * (1 + m) as f64 <= t)
            .map(|m| c[m])
            .sum()
    };
    let iy = |t: f64| -> f64 {
        (0..200)
            .map(|m| c[m] * (t - 0.1 * (1 + m) as f64).max(0.0))
            .sum()
    };
    let ys = rec.column("y").unwrap();
    let mut worst = 0.0f64;
    for (&t, &v) in rec.t.iter().zip(ys) {
        // Away from the jumps (multiples of 0.1), where a row is one side or the other.
        let units = t * 10.0;
        if (units - units.round()).abs() > 1e-6 {
            worst = worst.max((v - y(t)).abs());
        }
    }
    assert!(worst <= 1e-5 * 10.0, "y error {worst:e}");
    let exact = iy(20.0);
    let got = last(&rec, "iy");
    assert!(
        (got - exact).abs() <= 1e-5 * exact,
        "∫y(20) = {got}, exact {exact}"
    );
    assert!(
        stats.max_pending_breakpoints <= 64,
        "queue grew to {}",
        stats.max_pending_breakpoints
    );
}

/// Delays in series of a unit step at t0: the last delay's output is H(t - t0 - ΣD) and its
/// integral (stop - t0 - ΣD)+. Before, six delays aborted at 2.45 (the 5th image onward was
/// never queued at the default depth 4).
fn delays_in_series(t0: f64, delays: &[f64], stop: f64) {
    let mut yaml =
        format!("simulation: {{stop: {stop:?}}}\nblocks:\n  s: {{type: step, time: {t0:?}}}\n");
    let mut prev = "s".to_string();
    for (i, d) in delays.iter().enumerate() {
        yaml += &format!("  d{i}: {{type: transport_delay, delay: {d:?}, in: [{prev}]}}\n");
        prev = format!("d{i}");
    }
    yaml += &format!("  x: {{type: integrator, in: [{prev}]}}\nrecord: [{prev}, x]\n");
    let (rec, _) = run(&yaml);
    // The decimal sum; the f64 landings lie within rounding of it.
    let at = t0 + delays.iter().sum::<f64>();
    let e = max_error(&rec, &prev, 0.0, at - 1e-9, |_| 0.0).max(max_error(
        &rec,
        &prev,
        at + 1e-9,
        stop,
        |_| 1.0,
    ));
    assert!(e <= 1e-5, "delayed step error {e:e}");
    let x = last(&rec, "x");
    assert!(
        (x - (stop - at)).abs() <= 1e-5,
        "x(stop) = {x}, exact {}",
        stop - at
    );
}

#[test]
fn six_delays_in_series() {
    delays_in_series(0.35, &[0.35; 6], 5.0);
}

#[test]
fn ten_delays_in_series() {
    let delays: Vec<f64> = (1..=10).map(|k| k as f64 / 10.0).collect();
    delays_in_series(0.1, &delays, 8.0);
}

/// Issue #12, failure 3: a delayed jump a few ulps before stop. A step at 0.1 through 0.7 lands
/// at 0.7999999999999999, one ulp before stop = 0.8 (or 1e-14 before 0.8 + 1e-14); the second
/// delay's image (1.3) lies past stop. Stop absorbs the landing: the run ends normally, the
/// first delay's output at stop is the new value 1 (a step is `final` from its time on), and
/// its integral is (stop - 0.8)+ (0, or 1e-14), to rounding.
#[test]
fn delayed_jump_ulps_before_stop() {
    for stop in ["0.8", "0.8 + 1e-14"] {
        let yaml = format!(
            "simulation: {{stop: {stop}}}\nblocks:\n  s: {{type: step, time: 0.1}}\n  \
             d1: {{type: transport_delay, delay: 0.7, in: [s]}}\n  \
             d2: {{type: transport_delay, delay: 0.5, in: [d1]}}\n  \
             x: {{type: integrator, in: [d1]}}\nrecord: [d1, d2, x]\n"
        );
        let (rec, _) = run(&yaml);
        assert_eq!(last(&rec, "d1"), 1.0, "stop = {stop}");
        assert_eq!(last(&rec, "d2"), 0.0, "stop = {stop}");
        assert!(
            last(&rec, "x").abs() <= 1e-13,
            "stop = {stop}: x = {}",
            last(&rec, "x")
        );
    }
}

/// Checks every row of a long run as it arrives and keeps nothing: the delayed pulse must be
/// exactly 0 or 1 away from its edges (a jump not landed on would leave a segment of the
/// history straddling it, and reads inside it would give values in between).
struct PulseCheck {
    period: f64,
    shift: f64,
    rows: u64,
    worst: f64,
    last_x: f64,
}

impl Recorder for PulseCheck {
    fn start(&mut self, _names: &[String]) -> std::io::Result<()> {
        Ok(())
    }
    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        self.rows += 1;
        let phase = (t - self.shift) / self.period;
        let frac = phase - phase.floor();
        // Edges at frac = 0 and 1/2; rows within 1e-6 of a period of one are one side or the
        // other.
        let near_edge = frac < 1e-6 || (frac - 0.5).abs() < 1e-6 || frac > 1.0 - 1e-6;
        if !near_edge && t > self.shift {
            let exact = if frac < 0.5 { 1.0 } else { 0.0 };
            self.worst = self.worst.max((values[0] - exact).abs());
        }
        self.last_x = values[1];
        Ok(())
    }
}

/// Issue #12, failures 2 and 4 at scale: a pulse of period 2 (10^6 edges over 10^6 s) through
/// delays of 0.3 and 0.5 into an integrator. The twice-delayed pulse is on on
/// [2k + 0.8, 2k + 1.8); up to 10^6 that is 499 999 whole periods (1 each) and a part period of
/// 1.2 s of which 1 s is on: ∫ = 500 000. Tolerance 10 rtol relative. Every edge image must be
/// landed (the delayed pulse is exactly 0 or 1 off its edges) and the breakpoint queue and the
/// histories stay small all along (memory flat). Before, images past the 2^20-entry queue cap
/// were dropped silently.
#[test]
fn million_edge_pulse_through_two_delays() {
    let yaml = "simulation: {stop: 1e6, max_rows: 1e7}\nblocks:\n  p: {type: pulse, period: 2}\n  \
        d1: {type: transport_delay, delay: 0.3, in: [p]}\n  \
        d2: {type: transport_delay, delay: 0.5, in: [d1]}\n  \
        x: {type: integrator, in: [d2]}\nrecord: [d2, x]\n";
    let mut model = compile(yaml).unwrap();
    let mut check = PulseCheck {
        period: 2.0,
        shift: 0.8,
        rows: 0,
        worst: 0.0,
        last_x: f64::NAN,
    };
    let stats: RunStats = simulate(&mut model, &mut check).unwrap();
    assert!(check.rows > 3_000_000, "{} rows", check.rows);
    assert_eq!(
        check.worst, 0.0,
        "the delayed pulse is off by {}",
        check.worst
    );
    assert!(
        (check.last_x - 5e5).abs() <= 1e-5 * 5e5,
        "∫ = {}, exact 500000",
        check.last_x
    );
    assert!(
        stats.max_pending_breakpoints <= 8,
        "queue grew to {}",
        stats.max_pending_breakpoints
    );
    assert!(
        stats.max_history_segments <= 16,
        "history grew to {}",
        stats.max_history_segments
    );
}

/// Issue #12, failure 5: ∫ sign(sin 53 t) dt over [0, 100] at rtol 1e-8, every other option at
/// its default (max_step = 2 s, 17 half periods of the sine). With h = π/53 the half period,
/// n = floor(100/h) = 1687 crossings and r = 100 - n h, full periods cancel and
/// ∫ = r for n even, h - r for n odd. Exact to 1e-6. Before: 1619 of the 1687 crossings seen.
#[test]
fn sign_of_a_fast_sine_sees_every_crossing() {
    let yaml = "simulation: {stop: 100, rtol: 1e-8}\nblocks:\n  \
        s: {type: sine, frequency: 53}\n  g: {type: sign, in: [s]}\n  \
        x: {type: integrator, in: [g]}\nrecord: [x]\n";
    let (rec, stats) = run(yaml);
    let h = std::f64::consts::PI / 53.0;
    let n = (100.0 / h).floor();
    assert_eq!(n, 1687.0);
    let r = 100.0 - n * h;
    let exact = if n % 2.0 == 0.0 { r } else { h - r };
    let x = last(&rec, "x");
    assert!((x - exact).abs() <= 1e-6, "∫ = {x}, exact {exact}");
    assert_eq!(stats.events, 1687, "crossings located");
}

/// Issue #12, item 4: events of an unrelated block do not cost a smooth state its order. The
/// oscillator x'' = -x, x(0) = 1 is x = cos t; alongside it sign(sin 53 t) crosses zero 168
/// times in [0, 10] (floor(10 · 53/π)). At the default rtol 1e-6 the oscillator must stay within
/// rtol of cos t. Before, every event re-took all states from the 4th-order dense output:
/// max |x - cos t| = 9.5e-6 (and 28 of the crossings were missed).
#[test]
fn events_elsewhere_keep_a_smooth_state_accurate() {
    let yaml = "simulation: {stop: 10}\nblocks:\n  \
        v: {type: integrator, initial: 0, in: [nx]}\n  x: {type: integrator, initial: 1, in: [v]}\n  \
        nx: {type: gain, gain: -1, in: [x]}\n  s: {type: sine, frequency: 53}\n  \
        g: {type: sign, in: [s]}\n  gi: {type: integrator, in: [g]}\nrecord: [x, gi]\n";
    let (rec, stats) = run(yaml);
    assert_eq!(stats.events, 168);
    let e = max_error(&rec, "x", 0.0, 10.0, f64::cos);
    assert!(e <= 1e-6, "max |x - cos t| = {e:e}");
}

/// `zero_crossing_interval` tightens what the quarter points can miss. sign(sin t - 0.9999) is
/// +1 only within δ = arccos(0.9999) of each peak π/2 + 2πk: windows 2δ ≈ 0.028 s wide, far
/// narrower than a quarter of the 0.4 s steps (max_step = 20/50) this diagram's piecewise-linear
/// states allow. Checked at least every 0.005 s, both crossings of each of the three peaks in
/// [0, 20] (k = 0, 1, 2) are found: ∫ = -20 + 2 · 3 · 2δ, to 1e-9 at rtol 1e-10.
#[test]
fn zero_crossing_interval_finds_narrow_excursions() {
    let yaml = "simulation: {stop: 20, rtol: 1e-10, atol: 1e-12, zero_crossing_interval: 0.005}\n\
        blocks:\n  s: {type: sine, bias: -0.9999}\n  g: {type: sign, in: [s]}\n  \
        x: {type: integrator, in: [g]}\nrecord: [x]\n";
    let (rec, stats) = run(yaml);
    let delta = 0.9999f64.acos();
    let exact = -20.0 + 2.0 * 3.0 * 2.0 * delta;
    let x = last(&rec, "x");
    assert_eq!(stats.events, 6);
    assert!((x - exact).abs() <= 1e-9, "∫ = {x}, exact {exact}");
}

/// Images stop once the discontinuity is smooth enough not to matter, and nothing is lost by
/// that. The retarded loop x' = H(t) - x(t - 1), x = 0 before 0, passes an integrator once per
/// round, so its jump at 0 is a corner at 1, a jump in x'' at 2, ...: the images are landed up to
/// the 4th derivative (t = 4) and not beyond. Closed form by the method of steps: on [k, k + 1],
/// x = P_k(t - k) with P_0(s) = s and P_k(s) = P_{k-1}(1) + s - ∫_0^s P_{k-1}; every P_k is a
/// polynomial, computed exactly here from its coefficients. Tolerance 10 rtol (x stays within
/// [0, 2]).
#[test]
fn retarded_loop_images_stop_when_smooth() {
    let yaml = "simulation: {stop: 20}\nblocks:\n  h: {type: step, time: 0}\n  \
        e: {type: sum, signs: \"+-\", in: [h, xd]}\n  x: {type: integrator, in: [e]}\n  \
        xd: {type: transport_delay, delay: 1, in: [x]}\nrecord: [x]\n";
    let (rec, stats) = run(yaml);
    // Coefficients of P_k, lowest degree first.
    let mut polys: Vec<Vec<f64>> = vec![vec![0.0, 1.0]];
    for k in 1..20 {
        let prev = &polys[k - 1];
        let at_one: f64 = prev.iter().sum();
        let mut p = vec![at_one, 1.0];
        p.resize(prev.len() + 1, 0.0);
        for (i, c) in prev.iter().enumerate() {
            p[i + 1] -= c / (i + 1) as f64;
        }
        polys.push(p);
    }
    let exact = |t: f64| {
        let k = (t.floor() as usize).min(19);
        let s = t - k as f64;
        polys[k].iter().rev().fold(0.0, |acc, c| acc * s + c)
    };
    let e = max_error(&rec, "x", 0.0, 20.0, exact);
    assert!(e <= 1e-5 * 2.0, "max error {e:e}");
    // Landings: the images at 1, 2, 3, 4 and stop; the corner's 5th image onward is smooth.
    assert!(stats.breakpoints <= 6, "{} landings", stats.breakpoints);
}

/// The Fig. 3 case as a user runs it: `blocksim run` with the four `--set` overrides
/// exits 0, and the CSV carries N1's closed form for d_f (see
/// `fig03_disturbance_step_on_the_reference_model_image`): at t = 5, t' = 5 - 1.5 = 3.5,
/// d_f = 0.5 (1 - (1 + 3.5/0.8) e^(-3.5/0.8)); before the fix d_i switched 0.6 s late and d_f was
/// 0.5 (1 - (1 + 2.9/0.8) e^(-2.9/0.8)) = 0.4384 there (measured, exit 0), 0.028 off.
#[test]
fn fig03_override_case_through_the_cli() {
    let dir = support::temp_dir();
    let out = dir.join("fig03.csv");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .arg("run")
        .arg(shipped("fig03_rm_dtc_dipdt.yaml"))
        .args(["--set", "w_time=0.1", "--set", "Td=0.7", "--set", "Tm=0.7"])
        .args(["--set", "di_time=0.8", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success(), "exit status {status}");
    let (header, rows) = support::parse_csv(&std::fs::read_to_string(&out).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
    let col = header.iter().position(|h| h == "ctrl.d_f").unwrap();
    let row = rows
        .iter()
        .find(|r| (r[0] - 5.0).abs() < 1e-9)
        .expect("a row at t = 5");
    let s: f64 = 3.5 / 0.8;
    let exact = 0.5 * (1.0 - (1.0 + s) * (-s).exp());
    assert!(
        (row[col] - exact).abs() <= 1e-7 * 1.6,
        "d_f(5) = {}, exact {exact}",
        row[col]
    );
}
