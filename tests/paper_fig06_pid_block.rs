//! Fig. 6 rewritten with one `pid` block (diagrams/fig06_pid_block.yaml) against the shipped
//! diagram (diagrams/fig06_pid_2dof.yaml: ideal PID, series filter and setpoint prefilter as
//! transfer functions). The two are the same linear system (the coefficient match is derived
//! in the rewritten file's header), so at tight tolerances their responses agree to 1e-9, for
//! each of the paper's three prefilters, a mismatched model gain and an input disturbance.

mod common;

use common::{col, run_diagram, Tight};

#[test]
fn pid_block_reproduces_the_shipped_fig06() {
    let tight = Tight {
        rtol: 1e-12,
        atol: 1e-14,
        output_step: 0.01,
    };
    let cases: [&[(&str, &str)]; 3] = [
        &[],
        &[("b", "b1"), ("c", "c1")],
        &[("b", "b2"), ("c", "c2"), ("Km", "0.8"), ("Di", "-0.05")],
    ];
    for case in cases {
        let sets: Vec<(&str, String)> = case.iter().map(|(k, v)| (*k, v.to_string())).collect();
        let (shipped, _) = run_diagram("fig06_pid_2dof.yaml", &sets, tight);
        let (block, _) = run_diagram("fig06_pid_block.yaml", &sets, tight);
        // The same output grid: a grid row is stamped within rounding of its grid time (the
        // two diagrams land on different breakpoints, so the last ulps may differ).
        assert_eq!(shipped.t.len(), block.t.len(), "{case:?}: rows");
        let grid = shipped.t.iter().zip(&block.t);
        let off = grid.map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max);
        assert!(
            off <= 1e-9 * tight.output_step,
            "{case:?}: row times differ by {off}"
        );
        let (y0, y1) = (col(&shipped, "plant.y"), col(&block, "plant.y"));
        let (u0, u1) = (col(&shipped, "CQ"), col(&block, "pid"));
        let mut worst = (0.0f64, 0.0f64);
        for k in 0..y0.len() {
            worst.0 = worst.0.max((y0[k] - y1[k]).abs());
            worst.1 = worst.1.max((u0[k] - u1[k]).abs());
        }
        assert!(
            worst.0 < 1e-9,
            "{case:?}: plant output differs by {}",
            worst.0
        );
        assert!(
            worst.1 < 1e-9,
            "{case:?}: controller output differs by {}",
            worst.1
        );
        // Not a trivially passing comparison: the response is a real step response.
        let peak = y1.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(peak > 0.9, "{case:?}: peak {peak}");
    }
}
