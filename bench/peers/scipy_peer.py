#!/usr/bin/env python3
"""scipy_peer.py -- independent benchmark peer for the poroelastic tendon solver.

Same non-dimensional load-unload problem as cvode_band.c (ODE form with the
boundary eliminated, N uniform cells, FIB stress law, analytic tridiagonal
Jacobian), integrated with scipy.integrate.solve_ivp (BDF or Radau) in two
phases: [0, t1] under load s* = 0.069/2.8, then (t1, t2] with s* = 0, the
second call starting from the state at t1.

Usage:  python3 scipy_peer.py N RTOL ATOL [--method BDF|Radau] [--phi-out FILE]
Output: one line on stdout
  cells=N rtol=.. atol=.. wall_s=.. steps=.. rhs=.. jac=.. setups=.. rc1=.. phi1=..
Exit status 3 (one line on stderr) if numpy/scipy cannot be imported.
"""
import argparse
import math
import sys
import time
import warnings

try:
    import numpy as np
    import scipy.sparse as sp
    from scipy.integrate import solve_ivp
except Exception as exc:  # pragma: no cover - environment dependent
    sys.stderr.write(f"scipy_peer: skipped: numpy/scipy not importable ({exc})\n")
    sys.exit(3)

# FIB parameters (defaults; E_m in units of E_f).
C_F = 0.64
THETA0 = 0.29
NU = 0.3
E_M = 0.01
PHI0 = 0.55

S_STAR = 0.069 / 2.8  # = 0.024642857142857144
T1 = 3.0
T2 = 21.0

C1 = E_M / (4.0 * (1.0 + NU))
D1 = E_M / (6.0 * (1.0 - 2.0 * NU))
SIN2 = math.sin(THETA0) ** 2
COS3 = math.cos(THETA0) ** 3
SEC = 1.0 / math.cos(THETA0)
LIN_SLOPE = 2.0 * (1.0 - COS3) / (3.0 * SIN2)
K_MID = C_F / (3.0 * SIN2)


def fib_stress(phi):
    """s'(phi) and ds'/dphi, elementwise (numpy arrays)."""
    J = 1.0 + phi
    iJ = 1.0 / J
    s = 2.0 * (1.0 - C_F) * (C1 * (J - iJ) + D1 * (J - 1.0))
    ds = 2.0 * (1.0 - C_F) * (C1 * (1.0 + iJ * iJ) + D1)
    mid = (J >= 1.0) & (J < SEC)
    lin = J >= SEC
    s = s + np.where(mid, K_MID * (2.0 * J - 3.0 + iJ * iJ), 0.0) \
          + np.where(lin, C_F * (LIN_SLOPE * J - 1.0), 0.0)
    ds = ds + np.where(mid, K_MID * (2.0 - 2.0 * iJ ** 3), 0.0) \
            + np.where(lin, C_F * LIN_SLOPE, 0.0)
    return s, ds


def mobility(phi):
    """m(phi) = (phi/Phi0 + 1)^3 / (1 + phi)^2 and dm/dphi."""
    a = phi / PHI0 + 1.0
    ib = 1.0 / (1.0 + phi)
    m = a ** 3 * ib ** 2
    dm = 3.0 * a ** 2 / PHI0 * ib ** 2 - 2.0 * a ** 3 * ib ** 3
    return m, dm


def invert_stress(target):
    """Root of s'(phi) = target >= 0 by safeguarded Newton/bisection."""
    if target <= 0.0:
        return 0.0

    def f(x):
        s, ds = fib_stress(np.array([x]))
        return float(s[0]) - target, float(ds[0])

    lo, hi = 0.0, 1.0
    while f(hi)[0] < 0.0:
        lo, hi = hi, 2.0 * hi
    x = 0.5 * (lo + hi)
    eps = np.finfo(float).eps
    for _ in range(200):
        r, d = f(x)
        if r == 0.0:
            break
        if r > 0.0:
            hi = x
        else:
            lo = x
        xn = x - r / d
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        dx = abs(xn - x)
        x = xn
        if dx <= eps * abs(x) or hi - lo <= eps * abs(x):
            break
    return x


class Model:
    def __init__(self, n):
        self.n = n
        self.h = 1.0 / n
        self.sstar = 0.0
        self.phib = 0.0
        # Sparsity pattern of the tridiagonal Jacobian in CSC order, built once.
        # Column j holds rows j-1, j, j+1 (where they exist).
        rows, cols = [], []
        for j in range(n):
            for i in (j - 1, j, j + 1):
                if 0 <= i < n:
                    rows.append(i)
                    cols.append(j)
        self._rows = np.array(rows)
        self._cols = np.array(cols)
        counts = np.bincount(self._cols, minlength=n)
        self._indptr = np.concatenate(([0], np.cumsum(counts)))
        # Position in the data array of the three diagonals.
        key = self._rows - self._cols  # -1 super, 0 diag, +1 sub
        self._pos_diag = np.nonzero(key == 0)[0]    # (j, j), j = 0..n-1
        self._pos_super = np.nonzero(key == -1)[0]  # (j-1, j), j = 1..n-1
        self._pos_sub = np.nonzero(key == 1)[0]     # (j+1, j), j = 0..n-2

    def set_load(self, sstar):
        self.sstar = sstar
        self.phib = invert_stress(sstar)

    def rhs(self, t, phi):
        h = self.h
        s, _ = fib_stress(phi)
        q = np.empty(self.n + 1)
        mb, _ = mobility(np.array(self.phib))
        q[0] = -float(mb) * (s[0] - self.sstar) / (0.5 * h)
        m, _ = mobility(0.5 * (phi[:-1] + phi[1:]))
        q[1:-1] = -m * (s[1:] - s[:-1]) / h
        q[-1] = 0.0
        return -(q[1:] - q[:-1]) / h

    def jac(self, t, phi):
        n, h = self.n, self.h
        ih2 = 1.0 / (h * h)
        s, ds = fib_stress(phi)
        mb, _ = mobility(np.array(self.phib))
        m, dm = mobility(0.5 * (phi[:-1] + phi[1:]))
        g = 0.5 * dm * (s[1:] - s[:-1])
        aL = -(g - m * ds[:-1])  # h * dQ_i/dphi_{i-1}, faces i = 1..n-1
        aR = -(g + m * ds[1:])   # h * dQ_i/dphi_i
        diag = np.zeros(n)
        diag[0] = -float(mb) * ds[0] * 2.0 / h / h  # face 0: (dQ_0/dphi_0)/h
        diag[:-1] -= aL * ih2                        # f_{i-1} loses Q_i
        diag[1:] += aR * ih2                         # f_i gains Q_i
        sup = -aR * ih2  # d f_{i-1} / d phi_i
        sub = aL * ih2   # d f_i / d phi_{i-1}
        data = np.empty(self._rows.size)
        data[self._pos_diag] = diag
        data[self._pos_super] = sup
        data[self._pos_sub] = sub
        return sp.csc_matrix((data, self._rows, self._indptr), shape=(n, n))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("N", type=int)
    ap.add_argument("RTOL", type=float)
    ap.add_argument("ATOL", type=float)
    ap.add_argument("--method", choices=["BDF", "Radau"], default="BDF")
    ap.add_argument("--phi-out", metavar="FILE")
    a = ap.parse_args(argv)
    if a.N < 2 or not (a.RTOL > 0) or not (a.ATOL > 0):
        sys.stderr.write("scipy_peer: error: need N >= 2 and positive RTOL, ATOL\n")
        return 1

    # scipy's BDF allocates its difference array with np.empty and subtracts an
    # uninitialised row on early steps (bdf.py: D[order + 2] = d - D[order + 1]);
    # the row is not used before it is overwritten, but it can emit a spurious,
    # run-to-run random "invalid value encountered in subtract" warning.
    warnings.filterwarnings("ignore", message="invalid value encountered in subtract",
                            category=RuntimeWarning, module=r"scipy\.integrate\._ivp\.bdf")

    model = Model(a.N)
    y0 = np.zeros(a.N)
    phases = [(0.0, T1, S_STAR), (T1, T2, 0.0)]
    # Boundary roots are computed outside the timed region (as in cvode_band.c).
    phibs = [invert_stress(s) for _, _, s in phases]

    steps = nfev = njev = nlu = 0
    per_phase = []
    y = y0
    t_start = time.perf_counter()  # monotonic clock
    for (ta, tb, sstar), phib in zip(phases, phibs):
        model.sstar, model.phib = sstar, phib
        sol = solve_ivp(model.rhs, (ta, tb), y, method=a.method, jac=model.jac,
                        rtol=a.RTOL, atol=a.ATOL)
        if sol.status != 0 or sol.t[-1] != tb:
            sys.stderr.write(f"scipy_peer: error: solve_ivp failed on [{ta}, {tb}] "
                             f"(status {sol.status}): {sol.message}\n")
            return 1
        y = sol.y[:, -1].copy()
        if not np.all(np.isfinite(y)):
            sys.stderr.write(f"scipy_peer: error: non-finite state at t = {tb}\n")
            return 1
        phase_steps = len(sol.t) - 1  # every accepted step is stored when t_eval is None
        per_phase.append(f"{ta:g}:{tb:g}:{phase_steps}:{sol.nfev}:{sol.njev}:{sol.nlu}")
        steps += phase_steps
        nfev += sol.nfev
        njev += sol.njev
        nlu += sol.nlu
    wall = time.perf_counter() - t_start

    phi1 = y[-1] + (y[-1] - y[-2]) / 8.0
    J1 = 1.0 + phi1
    rc1 = 0.0 if J1 <= 1.0 else min(1.0, math.sqrt(1.0 - J1 ** -2) / math.sin(THETA0))

    if a.phi_out:
        h = 1.0 / a.N
        with open(a.phi_out, "w") as fp:
            fp.write("Z,phi\n")
            for i in range(a.N):
                fp.write(f"{(i + 0.5) * h:.17g},{float(y[i]):.17g}\n")

    print(f"cells={a.N} rtol={a.RTOL:g} atol={a.ATOL:g} wall_s={wall:.6f} "
          f"steps={steps} rhs={nfev} jac={njev} setups={nlu} "
          f"rc1={rc1:.17g} phi1={phi1:.17g} phases={','.join(per_phase)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
