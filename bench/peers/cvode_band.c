/*
 * cvode_band.c -- independent benchmark peer for the poroelastic tendon solver.
 *
 * Non-dimensional load-unload problem, ODE form with the boundary eliminated:
 *   unknowns phi_i, i = 0..N-1 on N uniform cells (h = 1/N, Z_i = (i+1/2)h),
 *   d phi_i/dt = -(Q_{i+1} - Q_i)/h,
 *   Q_0 = -m(phi_b) (s'(phi_0) - s*(t)) / (h/2),
 *   Q_i = -m((phi_{i-1}+phi_i)/2) (s'(phi_i) - s'(phi_{i-1})) / h,  i = 1..N-1,
 *   Q_N = 0,
 * with the FIB stress law s'(phi), mobility m(phi) = (phi/Phi_0+1)^3/(1+phi)^2,
 * load s* = 0.069/2.8 on [0, t1], 0 on (t1, t2], t1 = 3, t2 = 21.
 *
 * Solver: SUNDIALS CVODE (BDF, Newton), serial N_Vector, SUNBandMatrix
 * (mu = ml = 1) + SUNLinSol_Band, analytic tridiagonal Jacobian.
 *
 * Usage:  cvode_band N RTOL ATOL [PHI_OUT.csv]
 * Output: one line on stdout
 *   cells=N rtol=.. atol=.. wall_s=.. steps=.. rhs=.. jac=.. setups=.. rc1=.. phi1=..
 *
 * Build (SUNDIALS 6.4, Debian):
 *   cc -O2 -o cvode_band cvode_band.c -lsundials_cvode -lsundials_nvecserial \
 *      -lsundials_sunmatrixband -lsundials_sunlinsolband -lm
 * or against SUNDIALS 7 installed under PREFIX (static libraries):
 *   cc -O2 -I PREFIX/include -o cvode_band cvode_band.c -L PREFIX/lib -lsundials_cvode \
 *      -lsundials_nvecserial -lsundials_sunmatrixband -lsundials_sunlinsolband -lsundials_core -lm
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_types.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

/* SUNDIALS 7 (the source `sundials-sys` ships, built -O3 by `tendon bench --optimised-peer`) renamed
 * realtype and gives SUNContext_Create a communicator; the program is otherwise the same. */
#if SUNDIALS_VERSION_MAJOR >= 7
typedef sunrealtype realtype;
#define PEER_COMM SUN_COMM_NULL
#else
#define PEER_COMM NULL
#endif

/* ---------------------------------------------------------------- model -- */

/* FIB parameters (defaults; E_m in units of E_f). */
static const double C_F = 0.64;
static const double THETA0 = 0.29;
static const double NU = 0.3;
static const double E_M = 0.01;
static const double PHI0 = 0.55;

static const double S_STAR = 0.069 / 2.8; /* = 0.024642857142857144 */
static const double T1 = 3.0;
static const double T2 = 21.0;

typedef struct {
  double c1, d1;     /* matrix constants */
  double sin2, cos3; /* sin^2 theta0, cos^3 theta0 */
  double sec;        /* sec theta0 */
  double lin_slope;  /* 2(1-cos^3)/(3 sin^2) */
} Fib;

static Fib fib_new(void) {
  Fib f;
  double s = sin(THETA0), c = cos(THETA0);
  f.c1 = E_M / (4.0 * (1.0 + NU));
  f.d1 = E_M / (6.0 * (1.0 - 2.0 * NU));
  f.sin2 = s * s;
  f.cos3 = c * c * c;
  f.sec = 1.0 / c;
  f.lin_slope = 2.0 * (1.0 - f.cos3) / (3.0 * f.sin2);
  return f;
}

/* s'(phi) and its derivative d s'/d phi (= d/dJ since J = 1 + phi). */
static inline void fib_stress(const Fib *f, double phi, double *s, double *ds) {
  double J = 1.0 + phi;
  double iJ = 1.0 / J;
  double sm = 2.0 * (1.0 - C_F) * (f->c1 * (J - iJ) + f->d1 * (J - 1.0));
  double dsm = 2.0 * (1.0 - C_F) * (f->c1 * (1.0 + iJ * iJ) + f->d1);
  double sf, dsf;
  if (J < 1.0) {
    sf = 0.0;
    dsf = 0.0;
  } else if (J < f->sec) {
    double k = C_F / (3.0 * f->sin2);
    sf = k * (2.0 * J - 3.0 + iJ * iJ);
    dsf = k * (2.0 - 2.0 * iJ * iJ * iJ);
  } else {
    sf = C_F * (f->lin_slope * J - 1.0);
    dsf = C_F * f->lin_slope;
  }
  *s = sm + sf;
  *ds = dsm + dsf;
}

/* m(phi) and dm/dphi. */
static inline void mobility(double phi, double *m, double *dm) {
  double a = phi / PHI0 + 1.0;
  double b = 1.0 + phi;
  double a2 = a * a, ib = 1.0 / b;
  *m = a2 * a * ib * ib;
  *dm = 3.0 * a2 / PHI0 * ib * ib - 2.0 * a2 * a * ib * ib * ib;
}

/* Root of s'(phi) = target (target >= 0) by safeguarded Newton/bisection,
 * converged to machine precision. s' is strictly increasing in phi. */
static double invert_stress(const Fib *f, double target) {
  if (target <= 0.0) return 0.0; /* only s* >= 0 is used; s'(0) = 0 */
  double lo = 0.0, hi = 1.0, s, ds;
  for (fib_stress(f, hi, &s, &ds); s < target; fib_stress(f, hi, &s, &ds)) {
    lo = hi;
    hi *= 2.0;
  }
  double x = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    fib_stress(f, x, &s, &ds);
    double r = s - target;
    if (r == 0.0) break;
    if (r > 0.0) hi = x; else lo = x;
    double xn = x - r / ds;
    if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi); /* safeguard */
    double dx = fabs(xn - x);
    x = xn;
    if (dx <= 2.220446049250313e-16 * fabs(x) || hi - lo <= 2.220446049250313e-16 * fabs(x)) break;
  }
  return x;
}

typedef struct {
  Fib fib;
  sunindextype n;
  double h;
  double sstar; /* current boundary load s*(t) */
  double phib;  /* current boundary value phi_b */
  double *s, *ds, *q; /* work: s'(phi_i), ds'(phi_i), face fluxes (n+1) */
} Model;

static int rhs(realtype t, N_Vector y, N_Vector ydot, void *ud) {
  (void)t;
  Model *M = (Model *)ud;
  const sunindextype n = M->n;
  const double h = M->h, ih = 1.0 / h;
  const double *phi = N_VGetArrayPointer(y);
  double *f = N_VGetArrayPointer(ydot);
  double *s = M->s, *ds = M->ds, *q = M->q;
  for (sunindextype i = 0; i < n; ++i) fib_stress(&M->fib, phi[i], &s[i], &ds[i]);
  double mb, dmb;
  mobility(M->phib, &mb, &dmb);
  q[0] = -mb * (s[0] - M->sstar) * (2.0 * ih);
  for (sunindextype i = 1; i < n; ++i) {
    double m, dm;
    mobility(0.5 * (phi[i - 1] + phi[i]), &m, &dm);
    q[i] = -m * (s[i] - s[i - 1]) * ih;
  }
  q[n] = 0.0;
  for (sunindextype i = 0; i < n; ++i) f[i] = -(q[i + 1] - q[i]) * ih;
  return 0;
}

static int jac(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud,
               N_Vector t1, N_Vector t2, N_Vector t3) {
  (void)t; (void)fy; (void)t1; (void)t2; (void)t3;
  Model *M = (Model *)ud;
  const sunindextype n = M->n;
  const double h = M->h, ih = 1.0 / h, ih2 = ih * ih;
  const double *phi = N_VGetArrayPointer(y);
  double *s = M->s, *ds = M->ds;
  for (sunindextype i = 0; i < n; ++i) fib_stress(&M->fib, phi[i], &s[i], &ds[i]);
  /* For each face i = 1..n-1: aL = dQ_i/dphi_{i-1} * h, aR = dQ_i/dphi_i * h. */
  double mb, dmb;
  mobility(M->phib, &mb, &dmb);
  /* Diagonal contribution from face 0: df_0/dphi_0 += (dQ_0/dphi_0)/h. */
  double dq0 = -mb * ds[0] * (2.0 * ih);
  SM_ELEMENT_B(J, 0, 0) = dq0 * ih;
  for (sunindextype i = 1; i < n; ++i) SM_ELEMENT_B(J, i, i) = 0.0;
  for (sunindextype i = 1; i < n; ++i) {
    double m, dm;
    mobility(0.5 * (phi[i - 1] + phi[i]), &m, &dm);
    double g = 0.5 * dm * (s[i] - s[i - 1]);
    double aL = -(g - m * ds[i - 1]); /* h * dQ_i/dphi_{i-1} */
    double aR = -(g + m * ds[i]);     /* h * dQ_i/dphi_i     */
    /* f_{i-1} = -(Q_i - Q_{i-1})/h ; f_i = -(Q_{i+1} - Q_i)/h */
    SM_ELEMENT_B(J, i - 1, i - 1) -= aL * ih2;
    SM_ELEMENT_B(J, i - 1, i) = -aR * ih2;
    SM_ELEMENT_B(J, i, i - 1) = aL * ih2;
    SM_ELEMENT_B(J, i, i) += aR * ih2;
  }
  return 0;
}

/* ----------------------------------------------------------- utilities -- */

static void die(const char *what, int flag) {
  fprintf(stderr, "cvode_band: error: %s failed (flag %d)\n", what, flag);
  exit(1);
}
#define CHECK(call)                         \
  do {                                      \
    int flag_ = (call);                     \
    if (flag_ < 0) die(#call, flag_);       \
  } while (0)
#define CHECK_PTR(p, what)                                         \
  do {                                                             \
    if ((p) == NULL) {                                             \
      fprintf(stderr, "cvode_band: error: %s returned NULL\n", what); \
      exit(1);                                                     \
    }                                                              \
  } while (0)

static double parse_double(const char *s, const char *name) {
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (errno || end == s || *end != '\0' || !(v > 0.0) || !isfinite(v)) {
    fprintf(stderr, "cvode_band: error: %s must be a positive number, got '%s'\n", name, s);
    exit(1);
  }
  return v;
}

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct { long steps, rhs, jac, setups; } Stats;

static void add_stats(void *mem, Stats *st) {
  long v;
  CHECK(CVodeGetNumSteps(mem, &v));         st->steps += v;
  CHECK(CVodeGetNumRhsEvals(mem, &v));      st->rhs += v;
  CHECK(CVodeGetNumLinRhsEvals(mem, &v));   st->rhs += v; /* 0 with analytic J */
  CHECK(CVodeGetNumJacEvals(mem, &v));      st->jac += v;
  CHECK(CVodeGetNumLinSolvSetups(mem, &v)); st->setups += v;
}

static void usage(void) {
  fprintf(stderr, "usage: cvode_band N RTOL ATOL [PHI_OUT.csv]\n");
  exit(1);
}

int main(int argc, char **argv) {
  if (argc < 4 || argc > 5) usage();
  char *end;
  errno = 0;
  long nl = strtol(argv[1], &end, 10);
  if (errno || *end != '\0' || nl < 2) {
    fprintf(stderr, "cvode_band: error: N must be an integer >= 2, got '%s'\n", argv[1]);
    return 1;
  }
  const sunindextype n = (sunindextype)nl;
  const double rtol = parse_double(argv[2], "RTOL");
  const double atol = parse_double(argv[3], "ATOL");
  const char *phi_out = argc == 5 ? argv[4] : NULL;

  Model M;
  M.fib = fib_new();
  M.n = n;
  M.h = 1.0 / (double)n;
  M.s = malloc(sizeof(double) * (size_t)n);
  M.ds = malloc(sizeof(double) * (size_t)n);
  M.q = malloc(sizeof(double) * (size_t)(n + 1));
  CHECK_PTR(M.s, "malloc"); CHECK_PTR(M.ds, "malloc"); CHECK_PTR(M.q, "malloc");
  const double phib_load = invert_stress(&M.fib, S_STAR);

  SUNContext ctx;
  CHECK(SUNContext_Create(PEER_COMM, &ctx));
  N_Vector y = N_VNew_Serial(n, ctx);
  CHECK_PTR(y, "N_VNew_Serial");
  N_VConst(0.0, y);
  SUNMatrix A = SUNBandMatrix(n, 1, 1, ctx);
  CHECK_PTR(A, "SUNBandMatrix");
  SUNLinearSolver LS = SUNLinSol_Band(y, A, ctx);
  CHECK_PTR(LS, "SUNLinSol_Band");

  /* Phase 1: loading on [0, t1]. */
  M.sstar = S_STAR;
  M.phib = phib_load;

  Stats st = {0, 0, 0, 0}, p1 = {0, 0, 0, 0}, p2 = {0, 0, 0, 0};
  realtype t = 0.0;
  void *mem = CVodeCreate(CV_BDF, ctx);
  CHECK_PTR(mem, "CVodeCreate");

  const double t_start = now_s();
  CHECK(CVodeInit(mem, rhs, 0.0, y));
  CHECK(CVodeSetUserData(mem, &M));
  CHECK(CVodeSStolerances(mem, rtol, atol));
  CHECK(CVodeSetLinearSolver(mem, LS, A));
  CHECK(CVodeSetJacFn(mem, jac));
  CHECK(CVodeSetMaxNumSteps(mem, 10000000L));
  CHECK(CVodeSetStopTime(mem, T1));
  CHECK(CVode(mem, T1, y, &t, CV_NORMAL));
  if (t != T1) {
    fprintf(stderr, "cvode_band: error: phase 1 ended at t=%.17g, not t1=%g\n", t, T1);
    return 1;
  }
  add_stats(mem, &p1); /* CVodeReInit restarts the counters: each phase's own */

  /* Phase 2: unloading on (t1, t2]; the load jumps, so restart at t1. */
  M.sstar = 0.0;
  M.phib = 0.0;
  CHECK(CVodeReInit(mem, T1, y));
  CHECK(CVodeSetStopTime(mem, T2));
  CHECK(CVode(mem, T2, y, &t, CV_NORMAL));
  if (t != T2) {
    fprintf(stderr, "cvode_band: error: phase 2 ended at t=%.17g, not t2=%g\n", t, T2);
    return 1;
  }
  const double wall = now_s() - t_start;
  add_stats(mem, &p2);
  st.steps = p1.steps + p2.steps;
  st.rhs = p1.rhs + p2.rhs;
  st.jac = p1.jac + p2.jac;
  st.setups = p1.setups + p2.setups;

  const double *phi = N_VGetArrayPointer(y);
  const double phi1 = phi[n - 1] + (phi[n - 1] - phi[n - 2]) / 8.0;
  const double J1 = 1.0 + phi1;
  double rc1 = 0.0;
  if (J1 > 1.0) {
    rc1 = sqrt(1.0 - 1.0 / (J1 * J1)) / sin(THETA0);
    if (rc1 > 1.0) rc1 = 1.0;
  }

  if (phi_out) {
    FILE *fp = fopen(phi_out, "w");
    if (!fp) {
      fprintf(stderr, "cvode_band: error: cannot open '%s': %s\n", phi_out, strerror(errno));
      return 1;
    }
    fprintf(fp, "Z,phi\n");
    for (sunindextype i = 0; i < n; ++i)
      fprintf(fp, "%.17g,%.17g\n", ((double)i + 0.5) * M.h, phi[i]);
    if (fclose(fp) != 0) {
      fprintf(stderr, "cvode_band: error: writing '%s' failed\n", phi_out);
      return 1;
    }
  }

  printf("cells=%ld rtol=%g atol=%g wall_s=%.6f steps=%ld rhs=%ld jac=%ld setups=%ld "
         "rc1=%.17g phi1=%.17g phases=0:%g:%ld:%ld:%ld:%ld,%g:%g:%ld:%ld:%ld:%ld\n",
         (long)n, rtol, atol, wall, st.steps, st.rhs, st.jac, st.setups, rc1, phi1,
         T1, p1.steps, p1.rhs, p1.jac, p1.setups, T1, T2, p2.steps, p2.rhs, p2.jac, p2.setups);

  CVodeFree(&mem);
  SUNLinSolFree(LS);
  SUNMatDestroy(A);
  N_VDestroy(y);
  SUNContext_Free(&ctx);
  free(M.s); free(M.ds); free(M.q);
  return 0;
}
