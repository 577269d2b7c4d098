//! Zero crossings within a trial step: where the first sign change lies, on the dense output.

use super::*;

impl Run<'_, '_> {
    /// How many equal parts a step of `h` is checked in for zero crossings: its quarters (the
    /// points the delay histories use), or more to keep the parts within
    /// `zero_crossing_interval`.
    fn zero_crossing_parts(&self, h: f64) -> usize {
        match self.opts.zero_crossing_interval {
            Some(interval) => 4 * ((h / (4.0 * interval)).ceil() as usize).max(1),
            None => 4,
        }
    }

    /// The first part `[θ_lo, θ_hi]` of the trial step `[t, t + h]` over which a zero-crossing
    /// function changed sign, checking the interior points of [`Run::zero_crossing_parts`] in
    /// order and then the end (whose values `z1` holds). Leaves the values at `θ_lo` in `z0` and
    /// at `θ_hi` in `z1` (what `locate` starts from). Changes the signals of the blocks the
    /// functions read.
    pub(super) fn scan_crossings(
        &mut self,
        stepper: &dyn Stepper,
        t: f64,
        h: f64,
    ) -> Option<(f64, f64)> {
        let nz = self.z0.len();
        let parts = self.zero_crossing_parts(h);
        let cone = std::mem::take(&mut self.zero_crossing_cone);
        let mut z = std::mem::take(&mut self.z_point);
        let mut lo = 0.0;
        let mut found = None;
        for j in 1..parts {
            let theta = j as f64 / parts as f64;
            let tt = t + theta * h;
            stepper.dense(theta, &mut self.x_dense);
            let x = std::mem::take(&mut self.x_dense);
            self.sys.outputs_of(&cone, tt, &x, Side::Left);
            self.sys.zero_crossings(tt, &x, &mut z);
            self.x_dense = x;
            if (0..nz).any(|k| crossed(self.zsign[k], z[k])) {
                std::mem::swap(&mut self.z1, &mut z);
                found = Some((lo, theta));
                break;
            }
            std::mem::swap(&mut self.z0, &mut z);
            lo = theta;
        }
        self.z_point = z;
        self.zero_crossing_cone = cone;
        found.or_else(|| {
            (0..nz)
                .any(|k| crossed(self.zsign[k], self.z1[k]))
                .then_some((lo, 1.0))
        })
    }

    /// Locate the earliest zero crossing in `[lo, hi]` of the trial step `[t, t + h]`, with the
    /// values at `lo` in `z0` and at `hi` in `z1`; returns θ just past it.
    pub(super) fn locate(
        &mut self,
        stepper: &dyn Stepper,
        t: f64,
        h: f64,
        mut lo: f64,
        mut hi: f64,
    ) -> Result<f64> {
        let nz = self.z0.len();
        let tol = 1e-13 * t.abs().max(1.0) / h;
        // Values at lo, at hi, and scratch; given back below.
        let mut zlo = std::mem::take(&mut self.z0);
        let mut zhi = std::mem::take(&mut self.z1);
        let mut z = std::mem::take(&mut self.z_try);
        let mut retained = 0i32; // > 0: hi kept in a row; < 0: lo kept in a row
        for _ in 0..200 {
            if hi - lo <= tol {
                break;
            }
            // Secant estimate per crossing function, earliest wins.
            let mut theta = hi;
            for j in 0..nz {
                if crossed(self.zsign[j], zhi[j]) {
                    let (a, b) = (zlo[j], zhi[j]);
                    let est = if a != b {
                        lo + (hi - lo) * a / (a - b)
                    } else {
                        0.5 * (lo + hi)
                    };
                    theta = theta.min(est);
                }
            }
            if retained.abs() >= 2 || !(theta > lo && theta < hi) {
                theta = 0.5 * (lo + hi);
                retained = 0;
            }
            let span = hi - lo;
            theta = theta.clamp(lo + 0.01 * span, hi - 0.01 * span);
            stepper.dense(theta, &mut self.x_dense);
            let x = std::mem::take(&mut self.x_dense);
            self.sys.outputs(t + theta * h, &x, Side::Left);
            self.sys.zero_crossings(t + theta * h, &x, &mut z);
            self.x_dense = x;
            if (0..nz).any(|j| crossed(self.zsign[j], z[j])) {
                hi = theta;
                zhi.copy_from_slice(&z);
                retained = if retained > 0 { retained + 1 } else { 1 };
            } else {
                lo = theta;
                zlo.copy_from_slice(&z);
                retained = if retained < 0 { retained - 1 } else { -1 };
            }
        }
        self.z0 = zlo;
        self.z1 = zhi;
        self.z_try = z;
        Ok(hi)
    }
}
