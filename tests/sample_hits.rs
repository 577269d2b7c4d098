//! Simulink's sample-hit order (issue 14, item 4): at a sample hit every block's output is
//! computed after its inputs', a discrete block's hit being its output at that time, so a hold
//! samples what the hold before it puts out at the same hit; hits of several rates at one time
//! go in data order, then rate order (faster first).
//!
//! Every expected value is a closed form: a zero-order hold of period Ts fed by `f` outputs
//! f(floor(t/Ts)·Ts); all times and values here are exact binary fractions, so the checks are
//! to 1e-12 (the run's only rounding is in the delay history of the last test).

mod support;

use support::{compile, run};

/// The hold's closed form: f sampled at the last hit at or before t (rows at a hit show the
/// value from the right, after the hit).
fn held(f: impl Fn(f64) -> f64, ts: f64) -> impl Fn(f64) -> f64 {
    move |t| f((t / ts).floor() * ts)
}

fn assert_column(
    rec: &blocksim_engine::run::record::MemoryRecorder,
    name: &str,
    exact: impl Fn(f64) -> f64,
) {
    let column = rec
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"));
    assert!(!column.is_empty());
    for (&t, &v) in rec.t.iter().zip(column) {
        let want = exact(t);
        assert!(
            (v - want).abs() <= 1e-12,
            "{name}({t}) = {v}, expected {want}"
        );
    }
}

/// A unit ramp through two holds at the same rate: z1 = z2 = ramp(k Ts) at every hit, in
/// either declaration order (the old order gave z2 = [0, 0, 0.5, 1.0, 1.5]: z2 sampled z1's
/// value from before the hit).
#[test]
fn two_holds_in_a_chain_at_one_rate_are_equal() {
    let chain = [
        "  z1: {type: zero_order_hold, sample_time: 0.5, in: [r]}\n  z2: {type: zero_order_hold, sample_time: 0.5, in: [z1]}\n",
        "  z2: {type: zero_order_hold, sample_time: 0.5, in: [z1]}\n  z1: {type: zero_order_hold, sample_time: 0.5, in: [r]}\n",
    ];
    for blocks in chain {
        let (rec, _) = run(&format!(
            "simulation: {{stop: 2, output_step: 0.25}}\nblocks:\n  r: {{type: ramp, slope: 1}}\n{blocks}record: [z1, z2]\n"
        ));
        let ramp = |t: f64| t;
        assert_column(&rec, "z1", held(ramp, 0.5));
        assert_column(&rec, "z2", held(ramp, 0.5));
        assert_eq!(rec.column("z1"), rec.column("z2"));
        // 9 rows at 0, 0.25, ..., 2; the hits at 0, 0.5, 1, 1.5, 2 give 0, 0.5, 1, 1.5, 2.
        assert_eq!(rec.at("z2", 1.5), Some(1.5));
    }
}

/// Two rates, each feeding the other: a slow hold (Ts = 1) behind a fast one (Ts = 0.25) and
/// a fast one behind a slow one. At t = 1, 2, 3 both rates hit; the one behind reads the new
/// value of the one before it, so both chains give ramp(floor(t)).
/// slow(fast(r))(t) = fast(r)(floor(t)) = r(floor(floor(t)/0.25)·0.25) = r(floor(t));
/// fast(slow(r))(t) = slow(r)(floor(t/0.25)·0.25) = r(floor(floor(t/0.25)·0.25)) = r(floor(t)).
#[test]
fn two_rates_hit_together_in_data_order() {
    let (rec, _) = run(
        "simulation: {stop: 3, output_step: 0.125}\nblocks:\n  r: {type: ramp, slope: 2}\n  \
         slow_after: {type: zero_order_hold, sample_time: 1, in: [fast]}\n  \
         fast: {type: zero_order_hold, sample_time: 0.25, in: [r]}\n  \
         fast_after: {type: zero_order_hold, sample_time: 0.25, in: [slow]}\n  \
         slow: {type: zero_order_hold, sample_time: 1, in: [r]}\n\
         record: [fast, slow, slow_after, fast_after]\n",
    );
    let ramp = |t: f64| 2.0 * t;
    assert_column(&rec, "fast", held(ramp, 0.25));
    assert_column(&rec, "slow", held(ramp, 1.0));
    assert_column(&rec, "slow_after", |t| ramp(t.floor()));
    assert_column(&rec, "fast_after", |t| ramp(t.floor()));
    assert_eq!(rec.at("fast_after", 1.0), Some(2.0));
}

/// Hits of different rates with no data between them go faster rate first (Simulink's rate
/// order), whatever the declaration order.
#[test]
fn independent_rates_go_in_rate_order() {
    let model = compile(
        "simulation: {stop: 1}\nblocks:\n  r: {type: ramp}\n  \
         slow: {type: zero_order_hold, sample_time: 1, in: [r]}\n  \
         middle: {type: zero_order_hold, sample_time: 0.5, in: [r]}\n  \
         fast: {type: zero_order_hold, sample_time: 0.25, in: [r]}\nrecord: [slow]\n",
    )
    .unwrap();
    let sampled: Vec<&str> = model
        .sample_hit_order()
        .map(|b| model.block(b).path())
        .collect();
    assert_eq!(sampled, ["fast", "middle", "slow"]);
}

/// A hold behind a transport delay: the hold samples the delayed signal, and at a hit where the
/// delayed image of a jump lands it samples the new value (right side), as a hold at a step's
/// own switching time does. Step 0 -> 1 at 0.25 and a ramp, each through a delay of 0.25 into
/// a hold of 0.5: the step's image lands on the hit at 0.5, so z_step = 0 at 0 and 1 from 0.5
/// on; z_ramp(t) = d(floor(t/0.5)·0.5) with d(s) = -1 for s < 0.25 (the delay's initial
/// output), s - 0.25 after.
#[test]
fn a_hold_behind_a_delay_samples_the_delayed_value() {
    let (rec, _) = run("simulation: {stop: 2, output_step: 0.25}\nblocks:\n  \
         s: {type: step, time: 0.25, initial: 0, final: 1}\n  \
         ds: {type: transport_delay, delay: 0.25, in: [s]}\n  \
         zs: {type: zero_order_hold, sample_time: 0.5, in: [ds]}\n  \
         r: {type: ramp}\n  \
         dr: {type: transport_delay, delay: 0.25, initial: -1, in: [r]}\n  \
         zr: {type: zero_order_hold, sample_time: 0.5, in: [dr]}\n\
         record: [zs, zr]\n");
    assert_column(&rec, "zs", held(|s| if s < 0.5 { 0.0 } else { 1.0 }, 0.5));
    assert_column(
        &rec,
        "zr",
        held(|s| if s < 0.25 { -1.0 } else { s - 0.25 }, 0.5),
    );
}
