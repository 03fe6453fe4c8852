//! The band LU on Rust-owned storage: safe code on slices, the factorisations and substitutions the
//! module documentation describes. The C shells in the parent module hand it SUNDIALS' band matrix
//! as a [`BandView`] and the right-hand side as a slice.

use std::ffi::c_int;

use super::{Index, ILL_INPUT, LUFACT_FAIL, SUCCESS};

/// The factorisation the last setup made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Factors {
    /// No successful setup yet (or the last one hit a zero pivot).
    None,
    /// Tridiagonal, no row exchanges.
    Thomas,
    /// Tridiagonal with row exchanges.
    TridiagonalPivoting,
    /// General band LU.
    Band,
}

/// The solver's content (a `Box<Content>` behind `content`).
pub(crate) struct Content {
    pub(super) n: usize,
    pub(super) last_flag: Index,
    pub(crate) factors: Factors,
    // Tridiagonal factors: U's diagonal d, superdiagonals u1 and u2 (the fill, zero without
    // exchanges), the multipliers l_k = a_{k+1,k} (-1 / d_k) and whether rows k, k + 1 were exchanged;
    // for the back substitution the reciprocal pivots r_k = 1 / d_k and the scaled rows w1_k =
    // u1_k r_k, w2_k = u2_k r_k, so that x_k = y_k r_k - x_{k+1} w1_k - x_{k+2} w2_k has no division.
    d: Vec<f64>,
    l: Vec<f64>,
    u1: Vec<f64>,
    u2: Vec<f64>,
    swap: Vec<bool>,
    r: Vec<f64>,
    w1: Vec<f64>,
    w2: Vec<f64>,
    // General factors in SUNDIALS' layout: column j at band[j * ldim..], entry (i, j) at row
    // smu + i - j, smu = min(n - 1, mu + ml) leaving room for fill-in; pivot row of each column.
    ml: usize,
    smu: usize,
    ldim: usize,
    band: Vec<f64>,
    pivots: Vec<usize>,
}

/// The band matrix A as SUNDIALS stores it: A(i, j) = data[j * ldim + smu + i - j].
pub(super) struct BandView<'a> {
    pub(super) data: &'a [f64],
    pub(super) n: usize,
    pub(super) mu: usize,
    pub(super) ml: usize,
    pub(super) smu: usize,
    pub(super) ldim: usize,
}

impl BandView<'_> {
    /// A(i, j) for i in [j - mu, j + ml].
    fn get(&self, i: usize, j: usize) -> f64 {
        self.data[j * self.ldim + self.smu + i - j]
    }
}

/// A subnormal x (0 < |x| < 2.2e-308) as a zero of its sign, anything else as it is. Ahead of a
/// loading front the Newton corrections decay geometrically from cell to cell into the subnormal
/// range, where every multiply and divide of the substitution chain costs a microcode assist (about
/// a hundred cycles): flushing them made a 25,600-cell FIB run a third faster. The change to the
/// solution is below 2.2e-308 per entry, far under any tolerance.
#[inline(always)]
fn flush_subnormal(x: f64) -> f64 {
    if x.is_subnormal() {
        0.0f64.copysign(x)
    } else {
        x
    }
}

impl Content {
    /// An n x n solver's content before its first setup.
    pub(super) fn new(n: usize) -> Self {
        Content {
            n,
            last_flag: 0,
            factors: Factors::None,
            d: Vec::new(),
            l: Vec::new(),
            u1: Vec::new(),
            u2: Vec::new(),
            swap: Vec::new(),
            r: Vec::new(),
            w1: Vec::new(),
            w2: Vec::new(),
            ml: 0,
            smu: 0,
            ldim: 0,
            band: Vec::new(),
            pivots: vec![0; n],
        }
    }

    /// The reals and integers the factors hold (SUNDIALS' `space` counts).
    pub(super) fn space(&self) -> (usize, usize) {
        let reals = [&self.d, &self.l, &self.u1, &self.u2, &self.r, &self.w1, &self.w2, &self.band];
        (reals.iter().map(|v| v.capacity()).sum(), self.pivots.capacity() + self.swap.capacity() + 2)
    }

    /// Factor A, recording which factors were made; SUNDIALS' return conventions. (Not inlined into
    /// the `catch_unwind` closure, so that profiles name it.)
    #[inline(never)]
    pub(super) fn factor(&mut self, a: &BandView) -> c_int {
        let flag = if a.mu == 1 && a.ml == 1 { self.tridiagonal(a) } else { self.general(a) };
        self.last_flag = flag as Index;
        if flag > 0 {
            self.factors = Factors::None;
            LUFACT_FAIL
        } else {
            SUCCESS
        }
    }

    /// `bandGBTRF` for mu = ml = 1: at step k only rows k and k + 1 compete for the pivot, and an
    /// exchange moves u1_{k+1} into the fill position u2_k. Returns the zero-pivot flag (0, or the
    /// 1-based column of a zero pivot); the factors are Thomas's if no rows were exchanged.
    fn tridiagonal(&mut self, a: &BandView) -> usize {
        let n = a.n;
        let (d, l, u1, u2, swap) = (&mut self.d, &mut self.l, &mut self.u1, &mut self.u2, &mut self.swap);
        d.clear();
        d.extend((0..n).map(|k| a.get(k, k)));
        l.clear();
        l.extend((1..n).map(|k| a.get(k, k - 1)));
        u1.clear();
        u1.extend((1..n).map(|k| a.get(k - 1, k)));
        u2.clear();
        u2.resize(n.saturating_sub(2), 0.0);
        swap.clear();
        swap.resize(n.saturating_sub(1), false);
        self.factors = Factors::None;
        let mut exchanged = false;
        for k in 0..n.saturating_sub(1) {
            if l[k].abs() > d[k].abs() {
                // Row k + 1 is the pivot row: exchange rows k and k + 1 in columns k, k + 1, k + 2.
                exchanged = true;
                swap[k] = true;
                std::mem::swap(&mut d[k], &mut l[k]);
                std::mem::swap(&mut u1[k], &mut d[k + 1]);
                if k + 2 < n {
                    std::mem::swap(&mut u2[k], &mut u1[k + 1]);
                }
            }
            if d[k] == 0.0 {
                return k + 1; // a zero column: bandGBTRF's zero pivot
            }
            // bandGBTRF's multiplier -1 / d_k, exactly (negation is exact).
            let lk = l[k] * -(1.0 / d[k]);
            l[k] = lk;
            if u1[k] != 0.0 {
                d[k + 1] += u1[k] * lk;
            }
            if k + 2 < n && u2[k] != 0.0 {
                u1[k + 1] += u2[k] * lk;
            }
        }
        if n > 0 && d[n - 1] == 0.0 {
            return n;
        }
        self.r.clear();
        self.r.extend(d.iter().map(|&d| 1.0 / d));
        self.w1.clear();
        self.w1.extend(u1.iter().zip(&self.r).map(|(u, r)| u * r));
        self.w2.clear();
        self.w2.extend(u2.iter().zip(&self.r).map(|(u, r)| u * r));
        self.factors = if exchanged { Factors::TridiagonalPivoting } else { Factors::Thomas };
        0
    }

    /// Band LU with partial pivoting: `bandGBTRF` on a copy of A in SUNDIALS' layout.
    fn general(&mut self, a: &BandView) -> usize {
        let (n, mu, ml) = (a.n, a.mu, a.ml);
        self.factors = Factors::None;
        if n == 0 {
            self.factors = Factors::Band;
            return 0;
        }
        let smu = (n - 1).min(mu + ml);
        let ldim = smu + ml + 1;
        self.band.clear();
        self.band.resize(n * ldim, 0.0);
        for j in 0..n {
            for i in j.saturating_sub(mu)..=(n - 1).min(j + ml) {
                self.band[j * ldim + smu + i - j] = a.get(i, j);
            }
        }
        (self.ml, self.smu, self.ldim) = (ml, smu, ldim);
        self.pivots.resize(n, 0);
        let (band, p) = (&mut self.band, &mut self.pivots);
        for k in 0..n - 1 {
            let ck = k * ldim + smu; // (k, k); (i, k) at ck + i - k
            let last_row = (n - 1).min(k + ml);
            let mut l = k;
            let mut max = band[ck].abs();
            for i in k + 1..=last_row {
                if band[ck + i - k].abs() > max {
                    l = i;
                    max = band[ck + i - k].abs();
                }
            }
            p[k] = l;
            if band[ck + l - k] == 0.0 {
                return k + 1;
            }
            let swap = l != k;
            if swap {
                band.swap(ck + l - k, ck);
            }
            let mult = -1.0 / band[ck];
            for i in k + 1..=last_row {
                band[ck + i - k] *= mult;
            }
            for j in k + 1..=(n - 1).min(k + smu) {
                let cj = j * ldim + smu; // (j, j); (i, j) at cj + i - j, with i >= j - smu
                let (sl, sk) = (cj + l - j, cj + k - j);
                let a_kj = band[sl];
                if swap {
                    band[sl] = band[sk];
                    band[sk] = a_kj;
                }
                if a_kj != 0.0 {
                    for i in k + 1..=last_row {
                        band[cj + i - j] += a_kj * band[ck + i - k];
                    }
                }
            }
        }
        p[n - 1] = n - 1;
        if band[(n - 1) * ldim + smu] == 0.0 {
            return n;
        }
        self.factors = Factors::Band;
        0
    }

    /// x = A^-1 x with the last factors (not inlined, as `factor`).
    #[inline(never)]
    pub(super) fn solve(&self, x: &mut [f64]) -> c_int {
        match self.factors {
            Factors::Thomas => self.thomas_solve(x),
            Factors::TridiagonalPivoting => self.tridiagonal_solve(x),
            Factors::Band => self.general_solve(x),
            Factors::None => return ILL_INPUT,
        }
        SUCCESS
    }

    /// Without exchanges: y_{k+1} = x_{k+1} + y_k l_k forwards, then x_k = y_k r_k - x_{k+1} w1_k
    /// backwards. The back substitution's chain from x_{k+1} to x_k is one multiply and one subtract
    /// (`bandGBTRS` divides by d_k there); it rounds differently, by a few units of round-off per row.
    fn thomas_solve(&self, x: &mut [f64]) {
        if let Some((first, rest)) = x.split_first_mut() {
            let mut prev = *first;
            for (xi, &l) in rest.iter_mut().zip(&self.l) {
                *xi = flush_subnormal(*xi + prev * l);
                prev = *xi;
            }
        }
        if let (Some((last, head)), Some((&r_last, r))) = (x.split_last_mut(), self.r.split_last()) {
            *last = flush_subnormal(*last * r_last);
            let mut next = *last;
            for ((xi, &r), &w1) in head.iter_mut().rev().zip(r.iter().rev()).zip(self.w1.iter().rev()) {
                *xi = flush_subnormal(*xi * r - next * w1);
                next = *xi;
            }
        }
    }

    /// With exchanges: forwards, exchange x_k and x_{k+1} where the rows were, then x_{k+1} += x_k l_k;
    /// backwards x_k = (y_k r_k - x_{k+2} w2_k) - x_{k+1} w1_k, the x_{k+1} term last so that the
    /// chain from x_{k+1} to x_k is one multiply and one subtract.
    fn tridiagonal_solve(&self, x: &mut [f64]) {
        let mut rows = x.iter_mut();
        if let Some(mut prev) = rows.next() {
            for ((xi, &l), &swap) in rows.zip(&self.l).zip(&self.swap) {
                if swap {
                    std::mem::swap(prev, xi);
                }
                *xi = flush_subnormal(*xi + *prev * l);
                prev = xi;
            }
        }
        self.tridiagonal_back(x);
    }

    /// The back substitution of [`Self::tridiagonal_solve`].
    fn tridiagonal_back(&self, x: &mut [f64]) {
        let Some((last, head)) = x.split_last_mut() else { return };
        let Some((&r_last, r)) = self.r.split_last() else { return };
        *last = flush_subnormal(*last * r_last);
        let (mut next, mut next2) = (*last, 0.0); // x_{k+1}, x_{k+2}
                                                  // Row n - 2 has no fill term; rows 0..n - 2 have w2.
        let mut rows = head.iter_mut().rev().zip(r.iter().rev()).zip(self.w1.iter().rev());
        if let Some(((xi, &r), &w1)) = rows.next() {
            *xi = flush_subnormal(*xi * r - next * w1);
            (next2, next) = (next, *xi);
        }
        for (((xi, &r), &w1), &w2) in rows.zip(self.w2.iter().rev()) {
            *xi = flush_subnormal((*xi * r - next2 * w2) - next * w1);
            (next2, next) = (next, *xi);
        }
    }

    /// `bandGBTRS`: forward substitution with the row exchanges, then back substitution.
    fn general_solve(&self, b: &mut [f64]) {
        let (n, ml, smu, ldim, a) = (b.len(), self.ml, self.smu, self.ldim, &self.band);
        if n == 0 {
            return;
        }
        for k in 0..n - 1 {
            let l = self.pivots[k];
            let mult = b[l];
            if l != k {
                b[l] = b[k];
                b[k] = mult;
            }
            let ck = k * ldim + smu;
            for i in k + 1..=(n - 1).min(k + ml) {
                b[i] += mult * a[ck + i - k];
            }
        }
        for k in (0..n).rev() {
            let ck = k * ldim + smu;
            b[k] /= a[ck];
            let mult = -b[k];
            for i in k.saturating_sub(smu)..k {
                b[i] += mult * a[ck + i - k];
            }
        }
    }
}
