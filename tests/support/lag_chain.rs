//! The chain of lags of the stiff-solver tests (tests/engine_stiff.rs) and benchmarks
//! (benches/stiff.rs, which includes this file by its path): one diagram builder, so the bench
//! times the run the tests check against the cascade's closed form.

/// `n` lags `1/(τ_k s + 1)`, `τ_k = 10^(-3 + 3k/(n - 1))` (1 ms to 1 s, three decades), in
/// a chain driven by a unit step at 0, `simulation:` as given (the text inside its braces);
/// records `record`. The time constants and the diagram.
pub fn lag_chain(n: usize, simulation: &str, record: &str) -> (Vec<f64>, String) {
    let taus: Vec<f64> = (0..n)
        .map(|k| 10f64.powf(-3.0 + 3.0 * k as f64 / (n - 1) as f64))
        .collect();
    let mut yaml = format!("simulation: {{{simulation}}}\nblocks:\n  u: {{type: step, time: 0}}\n");
    for (k, tau) in taus.iter().enumerate() {
        let input = if k == 0 {
            "u".to_string()
        } else {
            format!("y{}", k - 1)
        };
        yaml +=
            &format!("  y{k}: {{type: transfer_fcn, tf: \"1/({tau:e}*s + 1)\", in: [{input}]}}\n");
    }
    yaml += &format!("record: [{record}]\n");
    (taus, yaml)
}
