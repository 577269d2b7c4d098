//! Bode plot of Fig. 3's input-disturbance response y/d_i, engine against closed form.
//!
//! `cargo run --release --example fig03_bode [OUT.svg]` prints the largest relative difference
//! between the two curves and draws both in OUT.svg (default `target/fig03_bode_check.svg`).
//! The committed figure `docs/figures/fig03_bode_di_y.svg` is the engine's curve alone, made
//! by `blocksim gallery` like every committed figure.
//!
//! * engine: `diagrams/fig03_rm_dtc_dipdt.yaml` at its nominal parameters (28), linearized at
//!   its initial state, from the input point `d_i` to `plant.y`, exactly what
//!   `blocksim freq diagrams/fig03_rm_dtc_dipdt.yaml --from d_i --to plant.y` computes;
//! * closed form (docs/paper.md, N4): `y/d_i = F_iy + P u_s/d_i`,
//!   `u_s/d_i = C_s (F_i Q_i e^(-Td s) - F_iy)/(1 + C_s P)`, `F_iy = P (1 - C_i Q_i e^(-Td s))`
//!   (24), with the bracket of `F_iy` evaluated without cancellation at small `|s|`;
//! * `F_iy` alone: the response the feedforward parts give without the stabilizer (`C_s = 0`).
//!
//! Frequencies: 4000 log-spaced points from 1e-3/Td to 1e2/Td.

use std::path::PathBuf;

use blocksim_engine::compile::compile_file;
use blocksim_engine::linear::freq::{self, Complex};
use blocksim_engine::linear::{self, InputPoint, Linearization};
use plotters::prelude::*;

type C = Complex<f64>;

fn c(v: f64) -> C {
    C::new(v, 0.0)
}

fn binom(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

fn factorial(k: usize) -> f64 {
    (1..=k).fold(1.0, |acc, i| acc * i as f64)
}

/// `(1 + To s)^n - (1 + b1 s + b2 s^2) e^(-Td s)`: direct for large `|s|`, its Taylor series
/// (whose first terms vanish analytically) for small `|s|` (as in tests/linear_paper.rs).
fn lag_minus_ff(n: u32, to: f64, td: f64, b: &[f64], s: C) -> C {
    let big = s.norm()
        * to.max(td)
            .max(b.iter().fold(0.0f64, |m, v| m.max(v.abs().sqrt())));
    if big > 0.5 {
        let ff = b.iter().rev().fold(c(0.0), |acc, &bk| acc * s + bk);
        return (c(1.0) + s * to).powu(n) - ff * (-s * td).exp();
    }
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
        if coef.abs() > 1e-13 * (1.0 + to.max(td)).powi(k as i32) {
            sum += sk * coef;
        }
        sk *= s;
    }
    sum
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let diagram = root.join("diagrams/fig03_rm_dtc_dipdt.yaml");
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/fig03_bode_check.svg"));

    // Nominal parameters (28), as in the diagram's defaults.
    let (ks, td, to) = (1.0f64, 0.4f64, 0.8f64);
    let km = ks;
    let (kp, kd, tfd) = (0.0791 / (km * td * td), 0.4612 / (km * td), td / 2.0);

    // Engine: the same path as `blocksim freq --from d_i --to plant.y`.
    let mut model = compile_file(&diagram, &[], &blocksim::registry())?;
    let op = linear::initial_operating_point(&mut model)?;
    let lin = Linearization::new(&model, &op)?;
    let sys = lin.system(&[InputPoint::additive("d_i")], &["plant.y".to_string()])?;
    let grid = freq::log_space(1e-3 / td, 1e2 / td, 4000)?;
    let engine = freq::response(&sys, &grid)?.values.remove(0);

    // Closed forms N4 and (24).
    let b1 = 4.0 * to + td;
    let b2 = 6.0 * to * to + 4.0 * to * td + td * td / 2.0;
    let tau = td / to;
    let alpha0 = 4.0 + 6.0 * tau + 2.0 * tau * tau + tau.powi(3) / 6.0;
    let mut analytic = Vec::with_capacity(grid.len());
    let mut fiy_only = Vec::with_capacity(grid.len());
    for &w in &grid {
        let s = C::new(0.0, w);
        let e = (-s * td).exp();
        let p = c(ks) * e / (s * s);
        let cs = (c(kp) + s * kd) / (c(1.0) + s * tfd);
        let lag = c(1.0) + s * to;
        let qi = c(1.0) / (lag * lag);
        let fi = c(km * to.powi(3)) * s * (s * to + alpha0) / (lag * lag);
        let fiy = p * lag_minus_ff(4, to, td, &[1.0, b1, b2], s) / lag.powu(4);
        let us_di = cs * (fi * qi * e - fiy) / (c(1.0) + cs * p);
        analytic.push(fiy + p * us_di);
        fiy_only.push(fiy);
    }

    let (mut worst, mut worst_w) = (0.0f64, 0.0f64);
    for k in 0..grid.len() {
        let rel = (engine[k] - analytic[k]).norm() / analytic[k].norm();
        if rel > worst {
            worst = rel;
            worst_w = grid[k];
        }
    }
    println!(
        "fig03 y/d_i: {} frequencies from {:e} to {:e} rad/s; max relative difference engine vs N4 = {:.3e} (at ω = {:.4e} rad/s)",
        grid.len(),
        grid[0],
        grid[grid.len() - 1],
        worst,
        worst_w
    );

    let curves: [(&str, &[C], RGBColor, u32); 3] = [
        (
            "engine: blocksim freq --from d_i --to plant.y",
            &engine,
            RGBColor(160, 200, 255),
            7,
        ),
        (
            "closed form N4: F_iy + P·u_s/d_i",
            &analytic,
            RGBColor(20, 60, 160),
            2,
        ),
        (
            "F_iy alone (no stabilizer, C_s = 0)",
            &fiy_only,
            RGBColor(214, 39, 40),
            2,
        ),
    ];
    let mags: Vec<Vec<f64>> = curves
        .iter()
        .map(|(_, v, _, _)| v.iter().map(|&x| freq::mag_db(x)).collect())
        .collect();
    let phases: Vec<Vec<f64>> = curves
        .iter()
        .map(|(_, v, _, _)| freq::unwrapped_phase_deg(v))
        .collect();

    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, (960, 720)).into_drawing_area();
        area.fill(&WHITE)?;
        let area = area.titled(
            "Fig. 3 RM-DTC, (28): y/d_i, engine vs closed form N4 (Td = 0.4, Tc = To = 0.8, Km = Ks = 1)",
            ("sans-serif", 18),
        )?;
        let panels = area.split_evenly((2, 1));
        let (w0, w1) = (grid[0], grid[grid.len() - 1]);
        for (panel, (ylabel, data)) in panels
            .iter()
            .zip([("|y/d_i| (dB)", &mags), ("phase (deg)", &phases)])
        {
            let (lo, hi) = data
                .iter()
                .flatten()
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let m = 0.06 * (hi - lo);
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .build_cartesian_2d((w0..w1).log_scale(), (lo - m)..(hi + m))?;
            chart
                .configure_mesh()
                .x_desc("ω (rad/s)")
                .y_desc(ylabel)
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(210, 210, 210))
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 14))
                .draw()?;
            for ((label, _, colour, width), ys) in curves.iter().zip(data.iter()) {
                let (colour, width) = (*colour, *width);
                let pts: Vec<(f64, f64)> = grid
                    .iter()
                    .zip(ys)
                    .map(|(&w, &y)| (w, y))
                    .filter(|p| p.1.is_finite())
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts, colour.stroke_width(width)))?
                    .label(*label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(width))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(("sans-serif", 13))
                .draw()?;
        }
        area.present()?;
    }
    std::fs::write(&out, svg)?;
    println!("wrote {}", out.display());
    Ok(())
}
