use super::*;
use crate::sundials::vector::NVector;

use crate::sundials::test_rng::Lcg;

/// Tridiagonal plus a few far-off entries (so that LU has fill-in and pivoting choices).
fn test_pattern(n: usize, rng: &mut Lcg) -> Pattern {
    let mut entries: Vec<(usize, usize)> = Pattern::banded(n, 1, 1).entries().collect();
    for _ in 0..2 * n {
        entries.push((rng.below(n), rng.below(n)));
    }
    Pattern::from_entries(n, entries)
}

/// Random values, the diagonal made dominant by its row's off-diagonal sum.
fn fill(pattern: &Pattern, rng: &mut Lcg, sink: &mut dyn MatrixSink, dense: &mut [f64]) {
    let n = pattern.n();
    let mut row_sums = vec![0.0; n];
    for (row, col) in pattern.entries() {
        if row != col {
            let v = 2.0 * rng.next() - 1.0;
            sink.set(row, col, v);
            dense[col * n + row] = v;
            row_sums[row] += v.abs();
        }
    }
    for (i, sum) in row_sums.iter().enumerate() {
        let v = if i % 2 == 0 { 1.0 + sum } else { -1.0 - sum };
        sink.set(i, i, v);
        dense[i * n + i] = v;
    }
}

/// Both sides of a comparison: our sparse matrix and solver, and SUNDIALS' dense LU.
struct Pair {
    sparse: SUNMatrix,
    ours: SUNLinearSolver,
    dense: SUNMatrix,
    reference: SUNLinearSolver,
    pattern: Arc<Pattern>,
    x: NVector,
    b: NVector,
    _ctx: std::rc::Rc<Context>,
}

impl Pair {
    fn new(pattern: Pattern) -> Self {
        let ctx = Context::new().unwrap();
        let n = pattern.n();
        let pattern = Arc::new(pattern);
        // SUNDIALS' dense solver, the reference, accepts only its own serial vectors.
        let x = NVector::new(&ctx, &vec![0.0; n], crate::sundials::Kernels::Sundials).unwrap();
        let b = NVector::new(&ctx, &vec![0.0; n], crate::sundials::Kernels::Sundials).unwrap();
        let sparse = new_matrix(&ctx, &pattern).unwrap();
        let ours = new_solver(&ctx, pattern.clone()).unwrap();
        // SAFETY: live context and vector of size n; NULLs are checked by the asserts.
        let (dense, reference) = unsafe {
            let dense = sundials_sys::SUNDenseMatrix(n as _, n as _, ctx.raw());
            assert!(!dense.is_null());
            let reference = sundials_sys::SUNLinSol_Dense(x.raw(), dense, ctx.raw());
            assert!(!reference.is_null());
            (dense, reference)
        };
        // SAFETY: both solvers are live.
        unsafe {
            assert_eq!(sundials_sys::SUNLinSolInitialize(ours), SUCCESS);
            assert_eq!(sundials_sys::SUNLinSolInitialize(reference), SUCCESS);
        }
        Self { sparse, ours, dense, reference, pattern, x, b, _ctx: ctx }
    }

    /// Fill both matrices with the same random values, as SUNDIALS would (zero, then the
    /// Jacobian callback writes through the sink), and set both solvers up.
    fn set_up(&mut self, rng: &mut Lcg) -> (c_int, c_int) {
        let n = self.pattern.n();
        // SAFETY: the matrices are live and not otherwise borrowed during these calls.
        unsafe {
            assert_eq!(sundials_sys::SUNMatZero(self.sparse), 0);
            assert_eq!(sundials_sys::SUNMatZero(self.dense), 0);
            let dense = std::slice::from_raw_parts_mut(sundials_sys::SUNDenseMatrix_Data(self.dense), n * n);
            let mut sink = SparseMut::new(self.sparse, &self.pattern).unwrap();
            fill(&self.pattern, rng, &mut sink, dense);
            (
                sundials_sys::SUNLinSolSetup(self.ours, self.sparse),
                sundials_sys::SUNLinSolSetup(self.reference, self.dense),
            )
        }
    }

    /// Solve with our solver into x, in place (x = b on entry) when asked.
    fn solve_ours(&mut self, rhs: &[f64], in_place: bool) -> (c_int, Vec<f64>) {
        self.b.as_mut_slice().copy_from_slice(rhs);
        self.x.as_mut_slice().fill(0.0);
        // SAFETY: live solver, matrix and vectors of size n.
        let flag = unsafe {
            if in_place {
                sundials_sys::SUNLinSolSolve(self.ours, self.sparse, self.b.raw(), self.b.raw(), 0.0)
            } else {
                sundials_sys::SUNLinSolSolve(self.ours, self.sparse, self.x.raw(), self.b.raw(), 0.0)
            }
        };
        let out = if in_place { self.b.as_slice() } else { self.x.as_slice() };
        (flag, out.to_vec())
    }

    fn solve_reference(&mut self, rhs: &[f64]) -> Vec<f64> {
        self.b.as_mut_slice().copy_from_slice(rhs);
        // SAFETY: live solver, matrix and vectors of size n.
        let flag = unsafe { sundials_sys::SUNLinSolSolve(self.reference, self.dense, self.x.raw(), self.b.raw(), 0.0) };
        assert_eq!(flag, SUCCESS);
        self.x.as_slice().to_vec()
    }
}

impl Drop for Pair {
    fn drop(&mut self) {
        // SAFETY: each object was created in `new` and is freed once, before the context.
        unsafe {
            sundials_sys::SUNLinSolFree(self.ours);
            sundials_sys::SUNLinSolFree(self.reference);
            sundials_sys::SUNMatDestroy(self.sparse);
            sundials_sys::SUNMatDestroy(self.dense);
        }
    }
}

fn max_relative_difference(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

/// y' = -A y with A = [[2, 1], [1, 2]] as a DAE on IDA, with the given Jacobian writer.
fn decay(jacobian: fn(f64, &mut dyn MatrixSink)) -> crate::sundials::Ida<impl crate::sundials::DaeEquations> {
    use crate::sundials::{Ida, LinearSolverKind};
    let tolerances = crate::sundials::test_tolerances();
    let residual = Box::new(|_t: f64, y: &[f64], yp: &[f64], r: &mut [f64]| {
        r[0] = yp[0] + 2.0 * y[0] + y[1];
        r[1] = yp[1] + y[0] + 2.0 * y[1];
        Ok(())
    });
    let jacobian = Box::new(move |_t: f64, cj: f64, _y: &[f64], _yp: &[f64], jac: &mut dyn MatrixSink| {
        jacobian(cj, jac);
        Ok(())
    });
    let kind = LinearSolverKind::Sparse(Arc::new(Pattern::banded(2, 1, 1)));
    let mut ida = Ida::new(
        &[true, true],
        crate::sundials::DaeClosures(residual, jacobian),
        kind,
        &tolerances,
        crate::sundials::Kernels::Rust,
    )
    .unwrap();
    ida.reinit(0.0, &[1.0, 0.0], &[-2.0, -1.0]).unwrap();
    ida.set_stop_time(1.0).unwrap();
    ida
}

#[test]
fn ida_integrates_with_the_sparse_solver() {
    let mut ida = decay(|cj, jac| {
        jac.set(0, 0, 2.0 + cj);
        jac.set(0, 1, 1.0);
        jac.set(1, 0, 1.0);
        jac.set(1, 1, 2.0 + cj);
    });
    while !ida.step(1.0).unwrap().reached_stop {}
    // Eigenvalues 1 and 3 with eigenvectors (1, -1) and (1, 1).
    let (slow, fast) = ((-1.0f64).exp() / 2.0, (-3.0f64).exp() / 2.0);
    let (y0, y1) = (ida.y()[0], ida.y()[1]);
    assert!((y0 - (fast + slow)).abs() < 1e-8 && (y1 - (fast - slow)).abs() < 1e-8, "y = ({y0}, {y1})");
    let stats = ida.statistics().unwrap();
    assert!(stats.jac_evals > 0 && stats.lin_setups > 0, "{stats:?}");
}

#[test]
fn a_jacobian_entry_outside_the_pattern_is_reported_not_unwound() {
    let mut ida = decay(|cj, jac| {
        jac.set(0, 0, 2.0 + cj);
        jac.set(5, 0, 1.0);
    });
    let e = loop {
        match ida.step(1.0) {
            Ok(step) => assert!(!step.reached_stop, "the Jacobian was never evaluated"),
            Err(e) => break e,
        }
    };
    assert!(
        matches!(&e, Error::Panic { callback: "jacobian", message } if message.contains("entry (5, 0) outside")),
        "{e}"
    );
}

/// Counts each thread's allocations, so a test can check that a call does not allocate.
struct Counting;

thread_local! {
    static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

// SAFETY: every request is forwarded unchanged to the system allocator; counting touches only a
// const-initialised thread-local without destructor, which never allocates.
unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { std::alloc::GlobalAlloc::alloc(&std::alloc::System, layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { std::alloc::GlobalAlloc::dealloc(&std::alloc::System, ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { std::alloc::GlobalAlloc::realloc(&std::alloc::System, ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn solves_and_refactorisations_reuse_their_storage() {
    let mut rng = Lcg(7);
    let n = 300;
    // Heavy fill (faer may pick its supernodal LU, whose numeric factorisation allocates), and
    // the tridiagonal structure of the model's Jacobians (simplicial LU).
    for (pattern, check_refactor) in [(test_pattern(n, &mut rng), false), (Pattern::banded(n, 1, 1), true)] {
        let mut pair = Pair::new(pattern);
        assert_eq!(pair.set_up(&mut rng), (SUCCESS, SUCCESS));
        pair.b.as_mut_slice().fill(1.0);
        // SAFETY: live solver, matrix and vectors of size n, used by nothing else meanwhile.
        let solve = |pair: &Pair| unsafe {
            sundials_sys::SUNLinSolSolve(pair.ours, pair.sparse, pair.x.raw(), pair.b.raw(), 0.0)
        };
        let before = allocations();
        for _ in 0..10 {
            assert_eq!(solve(&pair), SUCCESS);
        }
        assert_eq!(allocations() - before, 0, "solves allocated");
        if check_refactor {
            // The same values again: same pivots, same fill, so the factors fit their storage.
            let before = allocations();
            // SAFETY: live solver and matrix.
            assert_eq!(unsafe { sundials_sys::SUNLinSolSetup(pair.ours, pair.sparse) }, SUCCESS);
            assert_eq!(allocations() - before, 0, "refactorisation allocated");
            assert_eq!(solve(&pair), SUCCESS);
        }
    }
}

#[test]
fn patterns_are_sorted_deduplicated_csc() {
    let p = Pattern::from_entries(4, [(3, 0), (0, 0), (1, 2), (3, 0), (2, 2), (0, 3)]);
    assert_eq!(p.col_ptrs(), &[0, 2, 2, 4, 5]);
    assert_eq!(p.row_indices(), &[0, 3, 1, 2, 0]);
    assert_eq!(p.nnz(), 5);
    assert_eq!(p.position(3, 0), Some(1));
    assert_eq!(p.position(2, 2), Some(3));
    assert_eq!(p.position(1, 1), None);
    assert_eq!(p.position(0, 4), None);

    let band = Pattern::banded(5, 2, 1);
    let expected: Vec<(usize, usize)> =
        (0..5).flat_map(|j| (0..5).map(move |i| (i, j))).filter(|&(i, j)| j <= i + 2 && i <= j + 1).collect();
    assert_eq!(band, Pattern::from_entries(5, expected.iter().copied()));
    assert_eq!(band.nnz(), expected.len());
    assert_eq!(Pattern::banded(3, 0, 0).row_indices(), &[0, 1, 2]);
}

#[test]
#[should_panic(expected = "outside the 3 x 3 matrix")]
fn entries_outside_the_matrix_are_refused() {
    Pattern::from_entries(3, [(0, 3)]);
}

/// The reason the sink rewrites the pattern: SUNMatZero on a sparse matrix clears its indices.
#[test]
fn sun_mat_zero_clears_the_pattern_and_the_sink_writes_it_back() {
    let ctx = Context::new().unwrap();
    let pattern = Pattern::banded(6, 1, 1);
    let m = new_matrix(&ctx, &pattern).unwrap();
    // SAFETY: `m` is live and only used by this test; it is destroyed once at the end.
    unsafe {
        let ptrs = |m| std::slice::from_raw_parts(sundials_sys::SUNSparseMatrix_IndexPointers(m), 7).to_vec();
        assert_eq!(ptrs(m), [0, 2, 5, 8, 11, 14, 16]);
        assert!(matrix_values(m, &pattern).is_some());
        assert_eq!(sundials_sys::SUNMatZero(m), 0);
        assert_eq!(ptrs(m), [0; 7]);
        assert!(matrix_values(m, &pattern).is_none());
        let mut sink = SparseMut::new(m, &pattern).unwrap();
        sink.set(4, 5, 2.5);
        assert_eq!(ptrs(m), [0, 2, 5, 8, 11, 14, 16]);
        let values = matrix_values(m, &pattern).unwrap();
        assert_eq!(values[pattern.position(4, 5).unwrap()], 2.5);
        assert_eq!(values.iter().filter(|&&v| v != 0.0).count(), 1);
        sundials_sys::SUNMatDestroy(m);
    }
}

#[test]
#[should_panic(expected = "entry (0, 2) outside the sparse Jacobian pattern")]
fn setting_an_entry_outside_the_pattern_panics() {
    let ctx = Context::new().unwrap();
    let pattern = Pattern::banded(4, 1, 1);
    let m = new_matrix(&ctx, &pattern).unwrap();
    // SAFETY: `m` is live and only used here (leaked by the panic, which is fine in a test).
    let mut sink = unsafe { SparseMut::new(m, &pattern) }.unwrap();
    sink.set(0, 2, 1.0);
}

#[test]
fn sparse_lu_matches_sundials_dense_lu_across_refactorisations() {
    let mut rng = Lcg(20240607);
    let n = 60;
    let pattern = test_pattern(n, &mut rng);
    assert!(pattern.nnz() > 3 * n - 2, "the extra entries add off-band structure");
    let mut pair = Pair::new(pattern);
    for round in 0..3 {
        assert_eq!(pair.set_up(&mut rng), (SUCCESS, SUCCESS), "setup {round}");
        for _ in 0..2 {
            let rhs: Vec<f64> = (0..n).map(|_| 4.0 * rng.next() - 2.0).collect();
            let expected = pair.solve_reference(&rhs);
            for in_place in [false, true] {
                let (flag, x) = pair.solve_ours(&rhs, in_place);
                assert_eq!(flag, SUCCESS);
                let diff = max_relative_difference(&x, &expected);
                assert!(diff < 1e-12, "round {round}, in place {in_place}: relative difference {diff:e}");
            }
        }
        // SAFETY: live solver.
        assert_eq!(unsafe { sundials_sys::SUNLinSolLastFlag(pair.ours) }, SUCCESS as sunindextype);
    }
    // The symbolic factorisation was made once and reused by the later setups.
    // SAFETY: the solver is live and not in use.
    let lu = unsafe { content(pair.ours) }.unwrap();
    assert!(lu.symbolic.is_some() && lu.factored);
    // SAFETY: live solver.
    unsafe {
        assert_eq!(
            sundials_sys::SUNLinSolGetType(pair.ours),
            sundials_sys::SUNLinearSolver_Type_SUNLINEARSOLVER_DIRECT
        );
        assert_eq!(sundials_sys::SUNLinSolGetID(pair.ours), sundials_sys::SUNLinearSolver_ID_SUNLINEARSOLVER_CUSTOM);
    }
}

#[test]
fn a_zero_pivot_is_a_recoverable_failure() {
    let n = 5;
    let mut pair = Pair::new(Pattern::banded(n, 1, 1));
    // Rows 1 and 2 equal: numerically singular though structurally fine.
    let rows = [[2.0, 1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 1.0, 0.0, 0.0], [0.0, 1.0, 1.0, 0.0, 0.0]];
    // SAFETY: the matrix is live and only written here.
    let mut sink = unsafe { SparseMut::new(pair.sparse, &pair.pattern) }.unwrap();
    for (i, row) in rows.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            if pair.pattern.position(i, j).is_some() {
                sink.set(i, j, v);
            }
        }
    }
    sink.set(3, 3, 1.0);
    sink.set(4, 4, 1.0);
    // SAFETY: live solver and matrix.
    let setup = unsafe { sundials_sys::SUNLinSolSetup(pair.ours, pair.sparse) };
    let solve = if setup == SUCCESS { pair.solve_ours(&[1.0; 5], false).0 } else { setup };
    assert_eq!(solve, RECOVERABLE);
    // SAFETY: live solver.
    assert_eq!(unsafe { sundials_sys::SUNLinSolLastFlag(pair.ours) }, RECOVERABLE as sunindextype);
}

#[test]
fn a_structurally_singular_pattern_is_a_recoverable_setup_failure() {
    // Column 1 is empty.
    let mut pair = Pair::new(Pattern::from_entries(3, [(0, 0), (1, 0), (2, 2)]));
    // SAFETY: live solver and matrix (its values are zero, the pattern written at creation).
    let flag = unsafe { sundials_sys::SUNLinSolSetup(pair.ours, pair.sparse) };
    assert_eq!(flag, RECOVERABLE);
    assert_eq!(pair.solve_ours(&[1.0; 3], false).0, UNRECOVERABLE, "no factors to solve with");
}

#[test]
fn a_matrix_without_the_pattern_is_refused() {
    let pair = Pair::new(Pattern::banded(4, 1, 1));
    // SAFETY: live solver and matrix; SUNMatZero clears the pattern and nothing writes it back.
    unsafe {
        assert_eq!(sundials_sys::SUNMatZero(pair.sparse), 0);
        assert_eq!(sundials_sys::SUNLinSolSetup(pair.ours, pair.sparse), ILL_INPUT);
        // Nor any other kind of matrix.
        assert_eq!(sundials_sys::SUNLinSolSetup(pair.ours, pair.dense), ILL_INPUT);
    }
}
