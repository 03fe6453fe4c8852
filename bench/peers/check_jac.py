#!/usr/bin/env python3
"""check_jac.py -- sanity checks for the peer model in scipy_peer.py.

1. Analytic tridiagonal Jacobian vs a central finite-difference Jacobian of the
   right-hand side, at random states covering all three FIB branches
   (J < 1, 1 <= J < sec theta0, J >= sec theta0), under load and unloaded.
2. ds'/dphi and dm/dphi vs finite differences of s' and m.
3. phi_b = s'^{-1}(s*) (expected ~0.0599437) and the profile at t = t1 = 3.

Usage: python3 check_jac.py        (exit 0 if all checks pass, 1 otherwise)
"""
import sys

import numpy as np
from scipy.integrate import solve_ivp

import scipy_peer as P


def fd_jac(model, phi, eps):
    n = phi.size
    out = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = eps
        out[:, j] = (model.rhs(0.0, phi + e) - model.rhs(0.0, phi - e)) / (2 * eps)
    return out


def main():
    ok = True
    rng = np.random.default_rng(1)

    # 2. pointwise derivatives, away from the kinks at J = 1 and J = sec theta0
    x = np.concatenate([np.linspace(-0.05, -1e-3, 50), np.linspace(1e-3, P.SEC - 1 - 1e-3, 50),
                        np.linspace(P.SEC - 1 + 1e-3, 0.2, 50)])
    d = 1e-6
    s_hi, _ = P.fib_stress(x + d)
    s_lo, _ = P.fib_stress(x - d)
    _, ds = P.fib_stress(x)
    m_hi, _ = P.mobility(x + d)
    m_lo, _ = P.mobility(x - d)
    _, dm = P.mobility(x)
    e_s = np.max(np.abs((s_hi - s_lo) / (2 * d) - ds) / np.maximum(1e-3, np.abs(ds)))
    e_m = np.max(np.abs((m_hi - m_lo) / (2 * d) - dm) / np.maximum(1.0, np.abs(dm)))
    print(f"ds'/dphi rel err {e_s:.2e}   dm/dphi rel err {e_m:.2e}")
    ok &= e_s < 1e-6 and e_m < 1e-6

    # 1. full Jacobian
    n = 40
    model = P.Model(n)
    for sstar in (P.S_STAR, 0.0):
        model.set_load(sstar)
        phi = rng.uniform(-0.02, 0.08, n)  # spans all three branches
        A = model.jac(0.0, phi).toarray()
        F = fd_jac(model, phi, 1e-6)
        err = np.max(np.abs(A - F)) / np.max(np.abs(A))
        band = np.abs(np.subtract.outer(np.arange(n), np.arange(n))) > 1
        outside = np.max(np.abs(F[band]))
        print(f"s*={sstar:.6f}: max|J_an - J_fd|/max|J| = {err:.2e}, "
              f"max |J_fd| outside tridiagonal = {outside:.1e}")
        ok &= err < 1e-7 and outside == 0.0

    # 3. boundary value and loaded profile at t1
    phib = P.invert_stress(P.S_STAR)
    s_b, _ = P.fib_stress(np.array([phib]))
    print(f"phi_b = {phib:.17g}  (s'(phi_b) - s* = {float(s_b[0]) - P.S_STAR:.1e})")
    ok &= abs(phib - 0.0599437) < 1e-6
    n = 400
    model = P.Model(n)
    model.set_load(P.S_STAR)
    sol = solve_ivp(model.rhs, (0.0, P.T1), np.zeros(n), method="BDF", jac=model.jac,
                    rtol=1e-8, atol=1e-8)
    y = sol.y[:, -1]
    print(f"t = t1, N = {n}: phi in [{y.min():.7f}, {y.max():.7f}] "
          f"(far end at {y[-1] / phib:.4%} of phi_b)")
    ok &= y.max() <= phib * (1 + 1e-6) and y.min() > 0.99 * phib

    print("OK" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
