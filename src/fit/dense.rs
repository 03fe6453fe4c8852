//! Small dense linear algebra for the fit: a column-major matrix, least squares by Householder QR
//! (the damped steps, without forming J^T J, whose condition is the square of J's) and the singular
//! values by one-sided Jacobi rotations (the covariance and identifiability).

/// A dense matrix, column-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    pub rows: usize,
    pub cols: usize,
    data: Vec<f64>,
}

impl Matrix {
    pub fn zeros(rows: usize, cols: usize) -> Matrix {
        Matrix { rows, cols, data: vec![0.0; rows * cols] }
    }

    /// The matrix whose columns are `columns` (each of the same length).
    pub fn from_columns(columns: &[Vec<f64>]) -> Matrix {
        let rows = columns.first().map_or(0, Vec::len);
        let mut m = Matrix::zeros(rows, columns.len());
        for (j, c) in columns.iter().enumerate() {
            m.column_mut(j).copy_from_slice(c);
        }
        m
    }

    pub fn column(&self, j: usize) -> &[f64] {
        &self.data[j * self.rows..(j + 1) * self.rows]
    }

    pub fn column_mut(&mut self, j: usize) -> &mut [f64] {
        &mut self.data[j * self.rows..(j + 1) * self.rows]
    }

    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[j * self.rows + i]
    }

    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        self.data[j * self.rows + i] = v;
    }

    /// A x.
    pub fn times(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.rows];
        for (j, xj) in x.iter().enumerate() {
            for (yi, a) in y.iter_mut().zip(self.column(j)) {
                *yi += a * xj;
            }
        }
        y
    }

    /// A^T y.
    pub fn transpose_times(&self, y: &[f64]) -> Vec<f64> {
        (0..self.cols).map(|j| dot(self.column(j), y)).collect()
    }
}

pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub fn norm(a: &[f64]) -> f64 {
    // Scaled, so that residuals of 1e200 or 1e-200 do not overflow or vanish.
    let big = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    big * a.iter().map(|x| (x / big).powi(2)).sum::<f64>().sqrt()
}

/// The x minimising ||A x - b|| (A with at least as many rows as columns and full column rank), by
/// Householder QR.
pub fn least_squares(a: &Matrix, b: &[f64]) -> Vec<f64> {
    let (m, n) = (a.rows, a.cols);
    let mut q = a.clone();
    let mut y = b.to_vec();
    let mut diag = vec![0.0; n];
    for k in 0..n.min(m) {
        let column = &mut q.column_mut(k)[k..];
        let alpha = norm(column);
        if alpha == 0.0 {
            continue;
        }
        let alpha = if column[0] > 0.0 { -alpha } else { alpha };
        column[0] -= alpha;
        let v_norm2 = dot(column, column);
        diag[k] = alpha;
        let v = column.to_vec();
        for j in k + 1..n {
            let c = &mut q.column_mut(j)[k..];
            let s = 2.0 * dot(&v, c) / v_norm2;
            c.iter_mut().zip(&v).for_each(|(c, v)| *c -= s * v);
        }
        let s = 2.0 * dot(&v, &y[k..]) / v_norm2;
        y[k..].iter_mut().zip(&v).for_each(|(y, v)| *y -= s * v);
    }
    // R x = Q^T b: R's diagonal is `diag`, above it the reflected columns.
    let mut x = vec![0.0; n];
    for k in (0..n.min(m)).rev() {
        let sum: f64 = (k + 1..n).map(|j| q.get(k, j) * x[j]).sum();
        x[k] = if diag[k] == 0.0 { 0.0 } else { (y[k] - sum) / diag[k] };
    }
    x
}

/// The singular values of A (largest first) and the right singular vectors (the columns of V, in
/// the same order), by one-sided Jacobi rotations of A's columns.
pub fn svd(a: &Matrix) -> (Vec<f64>, Matrix) {
    let n = a.cols;
    let mut u = a.clone();
    let mut v = Matrix::zeros(n, n);
    (0..n).for_each(|j| v.set(j, j, 1.0));
    for _sweep in 0..60 {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                let (alpha, beta, gamma) =
                    (dot(u.column(p), u.column(p)), dot(u.column(q), u.column(q)), dot(u.column(p), u.column(q)));
                if gamma == 0.0 || gamma.abs() <= 1e-15 * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for m in [&mut u, &mut v] {
                    for i in 0..m.rows {
                        let (x, y) = (m.get(i, p), m.get(i, q));
                        m.set(i, p, c * x - s * y);
                        m.set(i, q, s * x + c * y);
                    }
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    let values: Vec<f64> = (0..n).map(|j| norm(u.column(j))).collect();
    order.sort_by(|&i, &j| values[j].total_cmp(&values[i]));
    let mut sorted = Matrix::zeros(n, n);
    for (k, &j) in order.iter().enumerate() {
        sorted.column_mut(k).copy_from_slice(v.column(j));
    }
    (order.iter().map(|&j| values[j]).collect(), sorted)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A least-squares solution makes the residual orthogonal to A's columns (the normal equations),
    /// and an exactly solvable system is solved.
    #[test]
    fn least_squares_meets_the_normal_equations() {
        let a = Matrix::from_columns(&[vec![1.0, 1.0, 1.0, 1.0], vec![0.0, 1.0, 2.0, 3.0], vec![0.0, 1.0, 4.0, 9.5]]);
        let b = [1.0, 2.5, 2.0, 7.0];
        let x = least_squares(&a, &b);
        let r: Vec<f64> = a.times(&x).iter().zip(&b).map(|(ax, b)| ax - b).collect();
        for g in a.transpose_times(&r) {
            assert!(g.abs() < 1e-12, "{g}");
        }
        let exact = a.times(&[0.5, -2.0, 3.0]);
        let x = least_squares(&a, &exact);
        for (x, e) in x.iter().zip([0.5, -2.0, 3.0]) {
            assert!((x - e).abs() < 1e-12, "{x}");
        }
    }

    /// The singular values of a matrix built as U diag(s) V^T with known orthogonal factors, and
    /// A V = U S column by column.
    #[test]
    #[allow(clippy::needless_range_loop)] // the factors' indices, as the formula writes them
    fn svd_recovers_known_singular_values() {
        let (c, s) = (0.6_f64, 0.8_f64);
        // V: a rotation in the (0, 1) plane; U's columns: orthonormal vectors of R^4.
        let v = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let u = [[0.5, 0.5, 0.5, 0.5], [0.5, -0.5, 0.5, -0.5], [0.5, 0.5, -0.5, -0.5]];
        let sigma = [3.0, 1e-4, 0.7];
        let mut a = Matrix::zeros(4, 3);
        for i in 0..4 {
            for j in 0..3 {
                a.set(i, j, (0..3).map(|k| u[k][i] * sigma[k] * v[j][k]).sum());
            }
        }
        let (values, vectors) = svd(&a);
        for (got, want) in values.iter().zip([3.0, 0.7, 1e-4]) {
            assert!((got - want).abs() < 1e-12, "{got} {want}");
        }
        for k in 0..3 {
            let av = a.times(vectors.column(k));
            assert!((norm(&av) - values[k]).abs() < 1e-12);
        }
    }
}
