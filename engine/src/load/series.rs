//! Truncated power series in one variable: sums, products, powers and the exponential
//! `e^(a s)`.
//!
//! A host's polynomial-valued functions are often defined by Taylor coefficients: the
//! `blocksim-paper` crate's `Niy(n, To, Td)` (N_iy of the paper's eq. (64)) is the series of
//! `e^(-Td s) [(1 + To s)^n - (1 + b s) e^(-Td s)]` past its double zero at `s = 0`, computed
//! here for any n, exact to rounding since only sums and products of a few terms are involved.
//! The engine itself evaluates no series: this is the toolkit for such functions.
//!
//! A [`Series`] has a fixed order: coefficients of `s^0 ..= s^order`, ascending. Combining two
//! series of different order gives the smaller order (higher terms would be wrong).

/// A power series truncated after `s^order`: `coeffs[k]` multiplies `s^k`,
/// `coeffs.len() == order + 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Ascending coefficients, exactly `order + 1` of them.
    pub coeffs: Vec<f64>,
}

impl Series {
    /// From ascending coefficients, truncated or zero-padded to `order`.
    pub fn new(coeffs: &[f64], order: usize) -> Series {
        let mut c: Vec<f64> = coeffs.iter().copied().take(order + 1).collect();
        c.resize(order + 1, 0.0);
        Series { coeffs: c }
    }

    /// The constant series `c`.
    pub fn constant(c: f64, order: usize) -> Series {
        Series::new(&[c], order)
    }

    /// The highest power kept.
    pub fn order(&self) -> usize {
        self.coeffs.len().saturating_sub(1)
    }

    /// The coefficient of `s^k` (0 beyond the order).
    pub fn coeff(&self, k: usize) -> f64 {
        self.coeffs.get(k).copied().unwrap_or(0.0)
    }

    /// `self + other`, of the smaller order.
    pub fn add(&self, other: &Series) -> Series {
        let order = self.order().min(other.order());
        let c: Vec<f64> = (0..=order)
            .map(|k| self.coeff(k) + other.coeff(k))
            .collect();
        Series { coeffs: c }
    }

    /// `self - other`, of the smaller order.
    pub fn sub(&self, other: &Series) -> Series {
        self.add(&other.scale(-1.0))
    }

    /// `k * self`.
    pub fn scale(&self, k: f64) -> Series {
        Series {
            coeffs: self.coeffs.iter().map(|c| c * k).collect(),
        }
    }

    /// `self * other` truncated to the smaller order (Cauchy product).
    pub fn mul(&self, other: &Series) -> Series {
        let order = self.order().min(other.order());
        let c: Vec<f64> = (0..=order)
            .map(|k| (0..=k).map(|i| self.coeff(i) * other.coeff(k - i)).sum())
            .collect();
        Series { coeffs: c }
    }

    /// `self^n` by repeated multiplication (exact to rounding for binomials like `1 + To s`).
    pub fn pow(&self, n: usize) -> Series {
        let mut r = Series::constant(1.0, self.order());
        for _ in 0..n {
            r = r.mul(self);
        }
        r
    }
}

/// The series of `e^(a s)` up to `s^order`: coefficients `a^k / k!`.
pub fn exp_series(a: f64, order: usize) -> Series {
    let mut c = Vec::with_capacity(order + 1);
    let mut term = 1.0;
    for k in 0..=order {
        if k > 0 {
            // a^k/k! built incrementally: no overflowing factorials, one rounding per step.
            term *= a / k as f64;
        }
        c.push(term);
    }
    Series { coeffs: c }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_basics() {
        // e^(a s) e^(b s) = e^((a+b) s)
        let p = exp_series(0.5, 6).mul(&exp_series(-1.5, 6));
        let q = exp_series(-1.0, 6);
        for k in 0..=6 {
            assert!((p.coeff(k) - q.coeff(k)).abs() < 1e-15);
        }
        // (1 + 2s)^3 = 1 + 6 s + 12 s^2 + 8 s^3 (binomial)
        assert_eq!(
            Series::new(&[1.0, 2.0], 5).pow(3).coeffs,
            vec![1.0, 6.0, 12.0, 8.0, 0.0, 0.0]
        );
        // mixed orders truncate to the smaller one
        assert_eq!(
            Series::new(&[1.0, 1.0], 1)
                .add(&Series::new(&[1.0, 1.0, 1.0], 2))
                .order(),
            1
        );
        assert_eq!(Series::new(&[1.0, 2.0, 3.0], 1).coeffs, vec![1.0, 2.0]);
        assert_eq!(
            Series::new(&[1.0], 3).sub(&Series::constant(1.0, 3)).coeffs,
            vec![0.0; 4]
        );
    }
}
