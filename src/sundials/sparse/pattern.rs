//! The fixed CSC pattern of a sparse Jacobian: safe code, no SUNDIALS.

use faer::sparse::SymbolicSparseColMatRef;

/// The positions of the structurally nonzero entries of an n x n matrix, column by column (CSC).
///
/// Invariants, established by the constructors and relied on by `SparseMut` and the solver:
/// - `col_ptrs.len() == n + 1`, `col_ptrs[0] == 0`, `col_ptrs` is non-decreasing and
///   `col_ptrs[n] == row_indices.len()`;
/// - the rows of column j are `row_indices[col_ptrs[j]..col_ptrs[j + 1]]`, each `< n`, strictly
///   increasing (sorted, no duplicates).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pattern {
    pub(super) n: usize,
    pub(super) col_ptrs: Vec<usize>,
    pub(super) row_indices: Vec<usize>,
}

impl Pattern {
    /// The pattern holding the given (row, col) entries; duplicates are merged, order is free.
    ///
    /// # Panics
    /// If an entry lies outside the n x n matrix.
    pub fn from_entries(n: usize, entries: impl IntoIterator<Item = (usize, usize)>) -> Self {
        let mut by_column: Vec<(usize, usize)> = entries
            .into_iter()
            .map(|(row, col)| {
                assert!(row < n && col < n, "entry ({row}, {col}) outside the {n} x {n} matrix");
                (col, row)
            })
            .collect();
        by_column.sort_unstable();
        by_column.dedup();
        let mut col_ptrs = vec![0; n + 1];
        for &(col, _) in &by_column {
            col_ptrs[col + 1] += 1;
        }
        for j in 0..n {
            col_ptrs[j + 1] += col_ptrs[j];
        }
        let row_indices = by_column.into_iter().map(|(_, row)| row).collect();
        Self { n, col_ptrs, row_indices }
    }

    /// Every entry (i, j) with `j <= i + upper` and `i <= j + lower`: a band matrix's pattern.
    pub fn banded(n: usize, upper: usize, lower: usize) -> Self {
        let mut col_ptrs = Vec::with_capacity(n + 1);
        let mut row_indices = Vec::new();
        col_ptrs.push(0);
        for j in 0..n {
            row_indices.extend(j.saturating_sub(upper)..n.min(j.saturating_add(lower).saturating_add(1)));
            col_ptrs.push(row_indices.len());
        }
        Self { n, col_ptrs, row_indices }
    }

    /// The matrix is n x n.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The number of structurally nonzero entries.
    pub fn nnz(&self) -> usize {
        self.row_indices.len()
    }

    /// Where each column's entries start (CSC), one more than the columns.
    pub fn col_ptrs(&self) -> &[usize] {
        &self.col_ptrs
    }

    /// The row of each entry, column by column.
    pub fn row_indices(&self) -> &[usize] {
        &self.row_indices
    }

    /// The (row, col) entries, column by column, rows increasing within a column.
    pub fn entries(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.n)
            .flat_map(move |j| self.row_indices[self.col_ptrs[j]..self.col_ptrs[j + 1]].iter().map(move |&i| (i, j)))
    }

    /// Where entry (row, col) is stored among the `nnz()` values, if it is in the pattern.
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        if col >= self.n {
            return None;
        }
        let start = self.col_ptrs[col];
        let rows = &self.row_indices[start..self.col_ptrs[col + 1]];
        rows.binary_search(&row).ok().map(|k| start + k)
    }

    /// The pattern as faer's symbolic CSC matrix.
    pub(super) fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptrs, None, &self.row_indices)
    }
}
