//! The embedding example (examples/embed.rs, issue 14, item 3) runs and ends with
//! `max |run1 - run2| = 0, y(10) = ...`, y(10) on Fig. 3's closed form.

use std::process::Command;

/// N2 (docs/paper.md, tests/paper_fig03.rs): at the nominal parameters the setpoint response is
/// the delayed reference model, y(t) = W [1 - (1 + t'/Tc) e^(-t'/Tc)], t' = t - w_time - Td.
/// The shipped Fig. 3 has W = 1, w_time = 1, Td = 0.4, Tc = 0.8, and the input disturbance
/// starts at di_time = 10, reaching y only after 10 + Td: so y(10) = 1 - (1 + 8.6/0.8)
/// e^(-8.6/0.8) = 1 - 11.75 e^(-10.75).
fn y10_closed_form() -> f64 {
    let t1: f64 = (10.0 - 1.0 - 0.4) / 0.8;
    1.0 - (1.0 + t1) * (-t1).exp()
}

#[test]
fn embed_example_runs_twice_bit_identically_and_ends_on_the_closed_form() {
    let out = Command::new(env!("CARGO"))
        .args(["run", "--release", "--quiet", "--example", "embed"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let last = stdout.lines().last().unwrap_or_default();
    let rest = last
        .strip_prefix("max |run1 - run2| = 0, y(10) = ")
        .unwrap_or_else(|| panic!("last line: {last:?}"));
    let y10: f64 = rest.parse().unwrap();
    // The file's own tolerances (rtol 1e-8, atol 1e-10) leave a global error of 10-100 times
    // that; 1e-6 is a bound the run meets with room, and far below y(10)'s 2.5e-4 distance
    // from 1 (a dead time or Tc misread moves it by more than 1e-4).
    let exact = y10_closed_form();
    assert!(
        (y10 - exact).abs() < 1e-6,
        "y(10) = {y10}, closed form {exact}"
    );
}
