//! Lookup tables: `lookup_1d`, `lookup_2d`, with the interpolation and extrapolation methods of
//! Simulink's n-D Lookup Table.
//!
//! Each input axis is cut by its *switch points* into regions, and inside a region the table is
//! one smooth function of the input: a segment of the line through two breakpoints (`linear`,
//! and beyond the ends with `extrapolation: linear`), one table value (`flat`, `nearest`, and
//! beyond the ends with `clip`), or the natural cubic spline (`cubic_spline`, smooth across its
//! interior breakpoints). The switch points are where that piece changes: the breakpoints for
//! `linear` and `flat`, the midpoints between them for `nearest`, the two end breakpoints only
//! for `cubic_spline`. The region is the block's mode, frozen within a step; the switch points
//! either side are zero-crossing functions, so every corner and jump is a located event. An
//! input exactly on a switch point at an event is a *tie*: the block then finds the region
//! from the input itself until the next event (see [`crate::discontinuities`]).

use blocksim_engine::block::{Block, LinearModel, Ports};
use blocksim_engine::load::spec::Value;
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::util::static_model;

/// Register the lookup tables, in listing order.
pub(crate) fn register(registry: &mut Registry) {
    for t in [&LOOKUP_1D, &LOOKUP_2D] {
        registry.register(*t);
    }
}

const INTERPOLATION_DOC: &str = "\"linear\" (segments between breakpoints), \"nearest\" (the value of the nearest breakpoint; halfway goes to the higher one), \"flat\" (the value of the breakpoint at or below the input) or \"cubic_spline\" (the natural cubic spline: zero second derivative at both ends; Simulink's spline end conditions may differ).";
const EXTRAPOLATION_DOC: &str = "Beyond the breakpoints: \"clip\" (the end value) or \"linear\" (the end segment's line; for cubic_spline the line with the spline's end slope). `flat` and `nearest` allow only \"clip\", as in Simulink.";

pub(crate) static LOOKUP_1D: BlockType = BlockType {
    name: "lookup_1d",
    summary: "1-D lookup table, as Simulink's n-D Lookup Table with one dimension: y = table(u) interpolated between strictly increasing breakpoints (corners and jumps are located zero crossings).",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "breakpoints",
            kind: ParamKind::NumberList,
            default: None,
            doc: "At least 2 finite, strictly increasing input values.",
        },
        ParamDoc {
            name: "table",
            kind: ParamKind::NumberList,
            default: None,
            doc: "The finite output values at the breakpoints (as many as breakpoints).",
        },
        ParamDoc {
            name: "interpolation",
            kind: ParamKind::Text,
            default: Some("linear"),
            doc: INTERPOLATION_DOC,
        },
        ParamDoc {
            name: "extrapolation",
            kind: ParamKind::Text,
            default: Some("clip"),
            doc: EXTRAPOLATION_DOC,
        },
    ],
    build: build_lookup_1d,
};

pub(crate) static LOOKUP_2D: BlockType = BlockType {
    name: "lookup_2d",
    summary: "2-D lookup table, as Simulink's 2-D Lookup Table: y = table(u1, u2), u1 along the rows and u2 along the columns (bilinear, nearest, flat or bicubic natural spline; corners and jumps are located zero crossings).",
    inputs: "u1 (selects the row), u2 (selects the column)",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "row_breakpoints",
            kind: ParamKind::NumberList,
            default: None,
            doc: "At least 2 finite, strictly increasing values of u1, one per table row.",
        },
        ParamDoc {
            name: "column_breakpoints",
            kind: ParamKind::NumberList,
            default: None,
            doc: "At least 2 finite, strictly increasing values of u2, one per table column.",
        },
        ParamDoc {
            name: "table",
            kind: ParamKind::Rows,
            default: None,
            doc: "A list of rows (`[[t11, t12, ...], [t21, ...]]`), finite, rows x columns as the breakpoints.",
        },
        ParamDoc {
            name: "interpolation",
            kind: ParamKind::Text,
            default: Some("linear"),
            doc: "\"linear\" (bilinear), \"nearest\", \"flat\" (per axis as in lookup_1d) or \"cubic_spline\" (the tensor product of the two axes' natural splines).",
        },
        ParamDoc {
            name: "extrapolation",
            kind: ParamKind::Text,
            default: Some("clip"),
            doc: EXTRAPOLATION_DOC,
        },
    ],
    build: build_lookup_2d,
};

/// How values between breakpoints are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Interpolation {
    Linear,
    Nearest,
    Flat,
    CubicSpline,
}

/// How values beyond the breakpoints are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Extrapolation {
    Clip,
    Linear,
}

fn methods(args: &BlockArgs) -> Result<(Interpolation, Extrapolation), BuildError> {
    let interpolation = match args.text("interpolation")?.unwrap_or("linear") {
        "linear" => Interpolation::Linear,
        "nearest" => Interpolation::Nearest,
        "flat" => Interpolation::Flat,
        "cubic_spline" => Interpolation::CubicSpline,
        other => {
            return Err(BuildError::param(
                "interpolation",
                format!("`interpolation` must be \"linear\", \"nearest\", \"flat\" or \"cubic_spline\", got \"{other}\""),
            ))
        }
    };
    let extrapolation = match args.text("extrapolation")?.unwrap_or("clip") {
        "clip" => Extrapolation::Clip,
        "linear" => Extrapolation::Linear,
        other => {
            return Err(BuildError::param(
                "extrapolation",
                format!("`extrapolation` must be \"clip\" or \"linear\", got \"{other}\""),
            ))
        }
    };
    if extrapolation == Extrapolation::Linear
        && matches!(interpolation, Interpolation::Nearest | Interpolation::Flat)
    {
        return Err(BuildError::param(
            "extrapolation",
            "`extrapolation: linear` needs `interpolation: linear` or `cubic_spline`; with `nearest` or `flat` only \"clip\" is possible (as in Simulink)",
        ));
    }
    Ok((interpolation, extrapolation))
}

/// Finite values, each checked.
fn finite_list(name: &str, values: &[f64]) -> Result<(), BuildError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(BuildError::param(
            name,
            format!(
                "`{name}` element {} must be a finite number, got {}",
                i + 1,
                values[i]
            ),
        )),
        None => Ok(()),
    }
}

/// At least 2, finite, strictly increasing; the message names the first offending element.
fn check_breakpoints(name: &str, bp: &[f64]) -> Result<(), BuildError> {
    if bp.len() < 2 {
        return Err(BuildError::param(
            name,
            format!("`{name}` needs at least 2 values, got {}", bp.len()),
        ));
    }
    finite_list(name, bp)?;
    for i in 1..bp.len() {
        if bp[i] <= bp[i - 1] {
            return Err(BuildError::param(
                name,
                format!(
                    "`{name}` must be strictly increasing: element {} ({}) is not above element {} ({})",
                    i + 1,
                    bp[i],
                    i,
                    bp[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

fn required_list(args: &BlockArgs, name: &str) -> Result<Vec<f64>, BuildError> {
    args.numbers(name)?
        .ok_or_else(|| BuildError::param(name, format!("missing required parameter `{name}`")))
}

/// Second derivatives of the natural cubic spline through `(x, y)` (tridiagonal solve).
fn natural_spline(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    // Thomas algorithm on the interior equations
    // h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i - d_{i-1}).
    let mut diag = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    for i in 1..n - 1 {
        let (h0, h1) = (x[i] - x[i - 1], x[i + 1] - x[i]);
        diag[i] = 2.0 * (h0 + h1);
        rhs[i] = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
        if i > 1 {
            let f = h0 / diag[i - 1];
            diag[i] -= f * h0;
            rhs[i] -= f * rhs[i - 1];
        }
    }
    for i in (1..n - 1).rev() {
        let h1 = x[i + 1] - x[i];
        m[i] = (rhs[i] - h1 * m[i + 1]) / diag[i];
    }
    m
}

/// The natural spline's second derivatives as a linear map of the data: `K[k * n + i]` is
/// M_k for the data `e_i` (the spline is linear in its data).
fn cardinal_second_derivatives(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut k = vec![0.0; n * n];
    let mut e = vec![0.0; n];
    for i in 0..n {
        e.iter_mut().for_each(|v| *v = 0.0);
        e[i] = 1.0;
        for (row, m) in natural_spline(x, &e).into_iter().enumerate() {
            k[row * n + i] = m;
        }
    }
    k
}

/// Weight of data point `i` in the natural spline of a `cubic_spline` axis at `u` in
/// `region` (0 below, 1 inside, 2 above), and its derivative: on segment k at x, with
/// A = (x_{k+1} - x)/h, B = (x - x_k)/h, S = A y_k + B y_{k+1} + ((A³ - A) M_k + (B³ - B) M_{k+1}) h²/6.
/// Beyond the ends: the end value (clip) or the end tangent (linear).
fn spline_weight(axis: &Axis, k_map: &[f64], i: usize, region: usize, u: f64) -> (f64, f64) {
    let bp = &axis.bp;
    let n = bp.len();
    let at = |k: usize, x: f64| -> (f64, f64) {
        let h = bp[k + 1] - bp[k];
        let (a, b) = ((bp[k + 1] - x) / h, (x - bp[k]) / h);
        let (mk, mk1) = (k_map[k * n + i], k_map[(k + 1) * n + i]);
        let delta = |j: usize| if i == j { 1.0 } else { 0.0 };
        let w = a * delta(k)
            + b * delta(k + 1)
            + ((a * a * a - a) * mk + (b * b * b - b) * mk1) * h * h / 6.0;
        let dw = (delta(k + 1) - delta(k)) / h
            + (-(3.0 * a * a - 1.0) * mk + (3.0 * b * b - 1.0) * mk1) * h / 6.0;
        (w, dw)
    };
    match region {
        1 => {
            let k = (bp.partition_point(|&b| b <= u).max(1) - 1).min(n - 2);
            at(k, u)
        }
        0 | 2 => {
            let (k, end) = if region == 0 {
                (0, bp[0])
            } else {
                (n - 2, bp[n - 1])
            };
            let (w, dw) = at(k, end);
            match axis.extrapolation {
                Extrapolation::Clip => (w, 0.0),
                Extrapolation::Linear => (w + dw * (u - end), dw),
            }
        }
        _ => unreachable!("a spline axis has three regions"),
    }
}

/// One input axis: its breakpoints, the switch points that cut it into regions, and where in
/// the table a region reads.
#[derive(Clone, Debug)]
struct Axis {
    bp: Vec<f64>,
    interpolation: Interpolation,
    extrapolation: Extrapolation,
    switch: Vec<f64>,
}

/// Where an axis reads: `(1 - w) T[i] + w T[i + 1]`, and `dw/du`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Weights {
    i: usize,
    w: f64,
    dw: f64,
}

impl Axis {
    fn new(bp: Vec<f64>, interpolation: Interpolation, extrapolation: Extrapolation) -> Axis {
        let switch = match interpolation {
            Interpolation::Linear | Interpolation::Flat => bp.clone(),
            Interpolation::Nearest => bp.windows(2).map(|p| 0.5 * (p[0] + p[1])).collect(),
            Interpolation::CubicSpline => vec![bp[0], bp[bp.len() - 1]],
        };
        Axis {
            bp,
            interpolation,
            extrapolation,
            switch,
        }
    }

    /// The region of `u`: how many switch points are at or below it (so a region is
    /// `[s_{r-1}, s_r)`: a switch point belongs to the region above it).
    fn region_of(&self, u: f64) -> usize {
        self.switch.partition_point(|&s| s <= u)
    }

    /// Is `u` exactly on a switch point? Which one.
    fn tie_of(&self, u: f64) -> Option<usize> {
        let r = self.region_of(u);
        (r > 0 && self.switch[r - 1] == u).then(|| r - 1)
    }

    /// The three zero-crossing functions of region `r` (or of a tie at switch point `j`): the
    /// switch points either side, and the tie's own point.
    fn zero_crossings(&self, region: usize, tie: Option<usize>, u: f64, z: &mut [f64]) {
        let last = self.switch.len() - 1;
        let (a, b, c) = match tie {
            Some(j) => (j.saturating_sub(1), j, (j + 1).min(last)),
            None => {
                let lo = region.saturating_sub(1);
                let hi = region.min(last);
                (lo, hi, hi)
            }
        };
        z[0] = u - self.switch[a];
        z[1] = u - self.switch[b];
        z[2] = u - self.switch[c];
    }

    /// The weights of region `r` at `u` (not for the interior of a cubic spline).
    fn weights(&self, region: usize, u: f64) -> Weights {
        let n = self.bp.len();
        match self.interpolation {
            Interpolation::Linear => {
                let seg = region.clamp(1, n - 1) - 1;
                let h = self.bp[seg + 1] - self.bp[seg];
                let outside = region == 0 || region == n;
                if outside && self.extrapolation == Extrapolation::Clip {
                    Weights {
                        i: seg,
                        w: if region == 0 { 0.0 } else { 1.0 },
                        dw: 0.0,
                    }
                } else {
                    Weights {
                        i: seg,
                        w: (u - self.bp[seg]) / h,
                        dw: 1.0 / h,
                    }
                }
            }
            Interpolation::Flat => Weights {
                i: region.clamp(1, n) - 1,
                w: 0.0,
                dw: 0.0,
            },
            Interpolation::Nearest => Weights {
                i: region,
                w: 0.0,
                dw: 0.0,
            },
            Interpolation::CubicSpline => unreachable!("spline axes are evaluated by Spline"),
        }
    }
}

/// Table value at `i` and `i + 1` (the same one past the end: its weight is then 0).
fn blend(table: &[f64], w: Weights) -> (f64, f64) {
    let a = table[w.i];
    let b = table[(w.i + 1).min(table.len() - 1)];
    (a + w.w * (b - a), w.dw * (b - a))
}

// ---------------------------------------------------------------------------------------------
// lookup_1d

/// `lookup_1d`: mode = region of `u` on its axis; `z` = the switch points either side.
#[derive(Clone, Debug)]
pub(crate) struct Lookup1d {
    axis: Axis,
    table: Vec<f64>,
    /// Natural-spline second derivatives at the breakpoints (`cubic_spline` only).
    second: Vec<f64>,
    region: usize,
    tie: Option<usize>,
}

impl Lookup1d {
    pub(crate) fn new(
        breakpoints: Vec<f64>,
        table: Vec<f64>,
        interpolation: Interpolation,
        extrapolation: Extrapolation,
    ) -> Result<Lookup1d, BuildError> {
        check_breakpoints("breakpoints", &breakpoints)?;
        finite_list("table", &table)?;
        if table.len() != breakpoints.len() {
            return Err(BuildError::param(
                "table",
                format!(
                    "`table` has {} values but `breakpoints` has {}: give one value per breakpoint",
                    table.len(),
                    breakpoints.len()
                ),
            ));
        }
        let second = if interpolation == Interpolation::CubicSpline {
            natural_spline(&breakpoints, &table)
        } else {
            Vec::new()
        };
        let axis = Axis::new(breakpoints, interpolation, extrapolation);
        Ok(Lookup1d {
            axis,
            table,
            second,
            region: 0,
            tie: None,
        })
    }

    /// Value and slope of the spline on segment `k` at `u`.
    fn spline(&self, k: usize, u: f64) -> (f64, f64) {
        let (x, y, m) = (&self.axis.bp, &self.table, &self.second);
        let h = x[k + 1] - x[k];
        let (a, b) = ((x[k + 1] - u) / h, (u - x[k]) / h);
        let v = a * y[k]
            + b * y[k + 1]
            + ((a * a * a - a) * m[k] + (b * b * b - b) * m[k + 1]) * h * h / 6.0;
        let dv = (y[k + 1] - y[k]) / h - (3.0 * a * a - 1.0) * h / 6.0 * m[k]
            + (3.0 * b * b - 1.0) * h / 6.0 * m[k + 1];
        (v, dv)
    }

    /// Value and slope at `u` in region `r`.
    fn eval(&self, region: usize, u: f64) -> (f64, f64) {
        if self.axis.interpolation != Interpolation::CubicSpline {
            return blend(&self.table, self.axis.weights(region, u));
        }
        let n = self.axis.bp.len();
        let bp = &self.axis.bp;
        match region {
            // Inside: the segment holding u (a search in the breakpoints; the spline is
            // smooth across them, so they are no events).
            1 => {
                let k = (bp.partition_point(|&b| b <= u).max(1) - 1).min(n - 2);
                self.spline(k, u)
            }
            0 => match self.axis.extrapolation {
                Extrapolation::Clip => (self.table[0], 0.0),
                Extrapolation::Linear => {
                    let (v, dv) = self.spline(0, bp[0]);
                    (v + dv * (u - bp[0]), dv)
                }
            },
            _ => match self.axis.extrapolation {
                Extrapolation::Clip => (self.table[n - 1], 0.0),
                Extrapolation::Linear => {
                    let (v, dv) = self.spline(n - 2, bp[n - 1]);
                    (v + dv * (u - bp[n - 1]), dv)
                }
            },
        }
    }
}

fn build_lookup_1d(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let (interpolation, extrapolation) = methods(args)?;
    Ok(Box::new(Lookup1d::new(
        required_list(args, "breakpoints")?,
        required_list(args, "table")?,
        interpolation,
        extrapolation,
    )?))
}

impl Block for Lookup1d {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_zero_crossings(3)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        let region = if self.tie.is_some() {
            self.axis.region_of(u[0])
        } else {
            self.region
        };
        y[0] = self.eval(region, u[0]).0;
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        self.axis.zero_crossings(self.region, self.tie, u[0], z);
    }
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        if u[0].is_nan() {
            return false; // the engine reports the non-finite signal
        }
        let region = self.axis.region_of(u[0]);
        let tie = self.axis.tie_of(u[0]);
        let changed = region != self.region || tie != self.tie;
        self.region = region;
        self.tie = tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], u: &[f64]) -> Option<LinearModel> {
        let slope = self.eval(self.region, u[0]).1;
        Some(static_model(
            vec![slope],
            Some(&format!("region {} (local slope)", self.region)),
        ))
    }
}

// ---------------------------------------------------------------------------------------------
// lookup_2d

/// `lookup_2d`: a region per axis; `z` = the three switch points of the row axis (u1), then
/// the three of the column axis (u2).
#[derive(Clone, Debug)]
pub(crate) struct Lookup2d {
    rows: Axis,
    cols: Axis,
    /// Row-major, `rows x cols`.
    table: Vec<f64>,
    /// `cubic_spline`: per axis, the natural spline's second derivatives at the breakpoints
    /// as a linear map of the data (`K[k * n + i]`: M_k for the data e_i).
    row_spline: Vec<f64>,
    col_spline: Vec<f64>,
    region: [usize; 2],
    tie: [Option<usize>; 2],
}

impl Lookup2d {
    pub(crate) fn new(
        row_breakpoints: Vec<f64>,
        column_breakpoints: Vec<f64>,
        table: Vec<Vec<f64>>,
        interpolation: Interpolation,
        extrapolation: Extrapolation,
    ) -> Result<Lookup2d, BuildError> {
        check_breakpoints("row_breakpoints", &row_breakpoints)?;
        check_breakpoints("column_breakpoints", &column_breakpoints)?;
        if table.len() != row_breakpoints.len() {
            return Err(BuildError::param(
                "table",
                format!(
                    "`table` has {} rows but `row_breakpoints` has {} values: give one row per row breakpoint",
                    table.len(),
                    row_breakpoints.len()
                ),
            ));
        }
        let mut flat = Vec::with_capacity(table.len() * column_breakpoints.len());
        for (i, row) in table.iter().enumerate() {
            if row.len() != column_breakpoints.len() {
                return Err(BuildError::param(
                    "table",
                    format!(
                        "`table` row {} has {} values but `column_breakpoints` has {}",
                        i + 1,
                        row.len(),
                        column_breakpoints.len()
                    ),
                ));
            }
            if let Some(j) = row.iter().position(|v| !v.is_finite()) {
                return Err(BuildError::param(
                    "table",
                    format!(
                        "`table` row {} element {} must be a finite number, got {}",
                        i + 1,
                        j + 1,
                        row[j]
                    ),
                ));
            }
            flat.extend_from_slice(row);
        }
        let (row_spline, col_spline) = if interpolation == Interpolation::CubicSpline {
            (
                cardinal_second_derivatives(&row_breakpoints),
                cardinal_second_derivatives(&column_breakpoints),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        Ok(Lookup2d {
            rows: Axis::new(row_breakpoints, interpolation, extrapolation),
            cols: Axis::new(column_breakpoints, interpolation, extrapolation),
            table: flat,
            row_spline,
            col_spline,
            region: [0, 0],
            tie: [None, None],
        })
    }

    /// Value and the two partial derivatives in regions `(r, c)`.
    fn eval(&self, region: [usize; 2], u1: f64, u2: f64) -> (f64, f64, f64) {
        if self.rows.interpolation == Interpolation::CubicSpline {
            // The tensor product of the two natural splines: sum_ij w_i(u1) v_j(u2) T_ij,
            // each axis's weights the cardinal splines' values (no storage: O(1) each).
            let nc = self.cols.bp.len();
            let (mut value, mut d1, mut d2) = (0.0, 0.0, 0.0);
            for i in 0..self.rows.bp.len() {
                let (w, dw) = spline_weight(&self.rows, &self.row_spline, i, region[0], u1);
                if w == 0.0 && dw == 0.0 {
                    continue;
                }
                for j in 0..nc {
                    let (v, dv) = spline_weight(&self.cols, &self.col_spline, j, region[1], u2);
                    let t = self.table[i * nc + j];
                    value += w * v * t;
                    d1 += dw * v * t;
                    d2 += w * dv * t;
                }
            }
            return (value, d1, d2);
        }
        let wr = self.rows.weights(region[0], u1);
        let wc = self.cols.weights(region[1], u2);
        let nc = self.cols.bp.len();
        let nr = self.rows.bp.len();
        let (i0, i1) = (wr.i, (wr.i + 1).min(nr - 1));
        let (j0, j1) = (wc.i, (wc.i + 1).min(nc - 1));
        let t = |i: usize, j: usize| self.table[i * nc + j];
        let along = |i: usize| t(i, j0) + wc.w * (t(i, j1) - t(i, j0));
        let (a, b) = (along(i0), along(i1));
        let d_cols = |i: usize| wc.dw * (t(i, j1) - t(i, j0));
        let value = a + wr.w * (b - a);
        let d1 = wr.dw * (b - a);
        let d2 = d_cols(i0) + wr.w * (d_cols(i1) - d_cols(i0));
        (value, d1, d2)
    }
}

fn table_rows(args: &BlockArgs) -> Result<Vec<Vec<f64>>, BuildError> {
    let not_rows = || {
        BuildError::param(
            "table",
            "`table` must be a list of rows, each a list of numbers: [[t11, t12], [t21, t22]]",
        )
    };
    let Some(value) = args.value("table") else {
        return Err(BuildError::param(
            "table",
            "missing required parameter `table`",
        ));
    };
    let Value::List(rows) = value else {
        return Err(not_rows());
    };
    rows.iter()
        .map(|row| match row {
            Value::List(items) => items
                .iter()
                .map(|v| {
                    blocksim_engine::registry::value_to_number(v, args.scope())
                        .map_err(|m| BuildError::param("table", m))
                })
                .collect(),
            _ => Err(not_rows()),
        })
        .collect()
}

fn build_lookup_2d(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let (interpolation, extrapolation) = methods(args)?;
    Ok(Box::new(Lookup2d::new(
        required_list(args, "row_breakpoints")?,
        required_list(args, "column_breakpoints")?,
        table_rows(args)?,
        interpolation,
        extrapolation,
    )?))
}

impl Block for Lookup2d {
    fn ports(&self) -> Ports {
        Ports::new(&["u1", "u2"], &["y"]).with_zero_crossings(6)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        let mut region = self.region;
        if self.tie[0].is_some() {
            region[0] = self.rows.region_of(u[0]);
        }
        if self.tie[1].is_some() {
            region[1] = self.cols.region_of(u[1]);
        }
        y[0] = self.eval(region, u[0], u[1]).0;
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        self.rows
            .zero_crossings(self.region[0], self.tie[0], u[0], &mut z[..3]);
        self.cols
            .zero_crossings(self.region[1], self.tie[1], u[1], &mut z[3..]);
    }
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        if u[0].is_nan() || u[1].is_nan() {
            return false;
        }
        let region = [self.rows.region_of(u[0]), self.cols.region_of(u[1])];
        let tie = [self.rows.tie_of(u[0]), self.cols.tie_of(u[1])];
        let changed = region != self.region || tie != self.tie;
        self.region = region;
        self.tie = tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], u: &[f64]) -> Option<LinearModel> {
        let (_, d1, d2) = self.eval(self.region, u[0], u[1]);
        Some(static_model(
            vec![d1, d2],
            Some(&format!(
                "row region {}, column region {} (local slope)",
                self.region[0], self.region[1]
            )),
        ))
    }
}
