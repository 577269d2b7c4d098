//! The sparse LU of `rodas4`'s stage matrix `E = I/(hγ) - J`, for a Jacobian stored by its
//! structural pattern ([`crate::run::jacobian`]).
//!
//! `E` has `J`'s pattern (which always holds the diagonal), fixed for the run, so the symbolic
//! analysis (faer's COLAMD fill-reducing column order, and its choice between a simplicial and
//! a supernodal factorization) is done once, in [`SparseLu::new`]; every new Jacobian or step
//! size is a numeric refactorization on it, with partial pivoting by rows. The workspaces of
//! the factorization and of the solves are sized there too. faer sizes the factors' own
//! buffers at the first numeric factorization and reuses their capacity afterwards (a later
//! pivot order with more fill may grow them once more).

use crate::run::solver::SparsityPattern;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

/// `E = I/(hγ) - J` in compressed columns, and its LU.
pub(crate) struct SparseLu {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Where each column's diagonal entry is in `values`.
    diagonal: Vec<usize>,
    values: Vec<f64>,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    factor_memory: MemBuffer,
    solve_memory: MemBuffer,
    factored: bool,
}

impl SparseLu {
    /// The symbolic analysis of `pattern`; None when faer cannot do it (out of memory) or the
    /// pattern lacks a diagonal entry.
    pub(crate) fn new(pattern: &SparsityPattern) -> Option<SparseLu> {
        let n = pattern.n;
        let diagonal = (0..n)
            .map(|j| {
                let rows = &pattern.row_idx[pattern.col_ptr[j]..pattern.col_ptr[j + 1]];
                rows.binary_search(&j).ok().map(|p| pattern.col_ptr[j] + p)
            })
            .collect::<Option<Vec<usize>>>()?;
        let structure =
            SymbolicSparseColMatRef::new_checked(n, n, &pattern.col_ptr, None, &pattern.row_idx);
        let symbolic = factorize_symbolic_lu(structure, Default::default()).ok()?;
        let factor_memory = MemBuffer::new(
            symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
        );
        let solve_memory = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        Some(SparseLu {
            n,
            col_ptr: pattern.col_ptr.clone(),
            row_idx: pattern.row_idx.clone(),
            diagonal,
            values: vec![0.0; pattern.nnz()],
            symbolic,
            numeric: NumericLu::new(),
            factor_memory,
            solve_memory,
            factored: false,
        })
    }

    /// The row of each entry, column by column (the pattern's).
    pub(crate) fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }

    /// Is this the analysis of `pattern`?
    pub(crate) fn is_for(&self, pattern: &SparsityPattern) -> bool {
        self.n == pattern.n && self.col_ptr == pattern.col_ptr && self.row_idx == pattern.row_idx
    }

    /// Build `E = diag · I - J` from `J`'s values (in the pattern's order) and factorize it;
    /// false when it is singular or a factor is not finite.
    pub(crate) fn factorize(&mut self, jacobian: &[f64], diag: f64) -> bool {
        for (e, j) in self.values.iter_mut().zip(jacobian) {
            *e = -j;
        }
        for &p in &self.diagonal {
            self.values[p] += diag;
        }
        let n = self.n;
        let matrix = SparseColMatRef::new(
            // The pattern was checked in `new`.
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx),
            &self.values,
        );
        let stack = MemStack::new(&mut self.factor_memory);
        self.factored = self
            .symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                matrix,
                Par::Seq,
                stack,
                Default::default(),
            )
            .is_ok();
        self.factored
    }

    /// Solve `E x = b` in place with the last factors. False when there are none or the
    /// solution is not finite (a zero pivot: faer's partial pivoting takes the largest
    /// entry of a column, zero included, and reports only a structurally empty one).
    pub(crate) fn solve(&mut self, b: &mut [f64]) -> bool {
        if !self.factored {
            return false;
        }
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let stack = MemStack::new(&mut self.solve_memory);
        lu.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(b, self.n, 1),
            Par::Seq,
            stack,
        );
        b.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pattern from dense columns (the entries that are non-zero), with the diagonal.
    fn pattern_of(dense: &[&[f64]]) -> SparsityPattern {
        let n = dense.len();
        let (mut col_ptr, mut row_idx) = (vec![0], Vec::new());
        for j in 0..n {
            for (i, row) in dense.iter().enumerate() {
                if row[j] != 0.0 || i == j {
                    row_idx.push(i);
                }
            }
            col_ptr.push(row_idx.len());
        }
        SparsityPattern {
            n,
            col_ptr,
            row_idx,
        }
    }

    #[test]
    fn solves_a_system_that_needs_pivoting() {
        // E = 1·I - J with J = I - A, so E = A = [[0, 2, 1], [1, 1, 0], [3, 0, 1]] (a zero
        // on the diagonal: the first column must pivot). A [1, 2, 1] = [5, 3, 4] by hand.
        let a: [&[f64]; 3] = [&[0.0, 2.0, 1.0], &[1.0, 1.0, 0.0], &[3.0, 0.0, 1.0]];
        let pattern = pattern_of(&a);
        let mut jacobian = Vec::new();
        for (j, column) in pattern.col_ptr.windows(2).enumerate() {
            for &i in &pattern.row_idx[column[0]..column[1]] {
                jacobian.push(f64::from(u8::from(i == j)) - a[i][j]);
            }
        }
        let mut lu = SparseLu::new(&pattern).expect("a pattern with its diagonal");
        assert!(lu.is_for(&pattern));
        assert!(lu.factorize(&jacobian, 1.0));
        let mut b = vec![5.0, 3.0, 4.0];
        assert!(lu.solve(&mut b));
        for (got, want) in b.iter().zip([1.0, 2.0, 1.0]) {
            assert!((got - want).abs() < 1e-15, "{b:?}");
        }
        // A second factorization on the same analysis: E = 2·I - J = A + I, and
        // (A + I) [1, 1, 1] = [4, 3, 5].
        assert!(lu.factorize(&jacobian, 2.0));
        let mut b = vec![4.0, 3.0, 5.0];
        assert!(lu.solve(&mut b));
        for got in &b {
            assert!((got - 1.0).abs() < 1e-15, "{b:?}");
        }
    }

    #[test]
    fn reports_a_singular_matrix() {
        // E = 1·I - J = [[1, 2], [2, 4]]: rank one.
        let pattern = pattern_of(&[&[1.0, 2.0], &[2.0, 4.0]]);
        // J = I - E, column by column: [0, -2], [-2, -3].
        let jacobian = [0.0, -2.0, -2.0, -3.0];
        let mut lu = SparseLu::new(&pattern).unwrap();
        let mut b = vec![1.0, 1.0];
        assert!(!(lu.factorize(&jacobian, 1.0) && lu.solve(&mut b)));
    }

    #[test]
    fn a_pattern_without_its_diagonal_is_refused() {
        let pattern = SparsityPattern {
            n: 2,
            col_ptr: vec![0, 1, 2],
            row_idx: vec![1, 0],
        };
        assert!(SparseLu::new(&pattern).is_none());
    }
}
