"""Independent references for the bench: a rotating Euler–Bernoulli cantilever in its own plane.

Hub frame, zero hub radius, transverse deflection w(x, t) (positive in the direction of
rotation), centrifugal tension T(x) = ρAΩ²(L² − x²)/2, Coriolis coupling with the (very stiff)
axial motion neglected:

    ρA ẅ + EI w'''' − (T w')' − c ρAΩ² w = −ρA Ω̇ x,

c = 1 in the plane of rotation (chordwise, the bench case), c = 0 out of it (flapwise). This is
the first-order ("geometrically stiffened") model of Kane, Ryan & Banerjee (1987). It is
discretised here with cubic Hermite beam elements (not the fe backend's quintic element),
integrated exactly by Gauss quadrature, and refined until the numbers stop changing.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

# Wright, Smith, Thresher & Wang (1982), J. Appl. Mech. 49:197, zero hub radius, first mode,
# out-of-plane (flapwise) λ1 = ω√(ρAL⁴/EI) at δ = Ω√(ρAL⁴/EI). The same numbers appear in
# Hodges & Rutkowski (1981) and Yoo & Shin (1998). Recalled values: checked against the solver
# below (tests/test_bench.py), not read off a scan. In-plane: λ_c² = λ_f² − δ² exactly (the
# equations differ only by the −ρAΩ²w term and share their mode shapes).
WRIGHT_1982_FLAPWISE = {0: 3.5160, 1: 3.6816, 2: 4.1373, 3: 4.7973, 4: 5.5850, 5: 6.4495,
                        6: 7.3604, 7: 8.2996, 8: 9.2568, 9: 10.2257, 10: 11.2023}


def _hermite_element(h):
    """Cubic Hermite shape functions (values, slopes, curvatures) at 4 Gauss points of an
    element of length h: arrays (4, n_gauss), and the weights and stations (0..h)."""
    g, wts = np.polynomial.legendre.leggauss(6)
    e = (g + 1) / 2
    N = np.array([1 - 3 * e**2 + 2 * e**3, h * (e - 2 * e**2 + e**3), 3 * e**2 - 2 * e**3, h * (-e**2 + e**3)])
    dN = np.array([-6 * e + 6 * e**2, h * (1 - 4 * e + 3 * e**2), 6 * e - 6 * e**2, h * (-2 * e + 3 * e**2)]) / h
    d2N = np.array([-6 + 12 * e, h * (-4 + 6 * e), 6 - 12 * e, h * (-2 + 6 * e)]) / h**2
    return N, dN, d2N, wts * h / 2, e * h


def rotating_beam_matrices(n_el: int, L=1.0, EI=1.0, rhoA=1.0):
    """Mass M, bending K, geometric G (for Ω = 1: ∫T/Ω² w'δw'), softening S (= ∫ρA w δw, i.e. M)
    and tangential load f (∫ρA x δw) of the clamped-free beam, clamp dofs removed."""
    h = L / n_el
    N, dN, d2N, w, xg = _hermite_element(h)
    nd = 2 * (n_el + 1)
    M, K, G = np.zeros((nd, nd)), np.zeros((nd, nd)), np.zeros((nd, nd))
    f = np.zeros(nd)
    for k in range(n_el):
        x = k * h + xg
        T = rhoA * (L**2 - x**2) / 2
        sl = slice(2 * k, 2 * k + 4)
        M[sl, sl] += rhoA * (N * w) @ N.T
        K[sl, sl] += EI * (d2N * w) @ d2N.T
        G[sl, sl] += (dN * (w * T)) @ dN.T
        f[sl] += rhoA * (N * (w * x)).sum(1)
    free = slice(2, nd)
    return M[free, free], K[free, free], G[free, free], f[free]


def rotating_beam_lambda(delta, n_modes=1, n_el=40, chordwise=True):
    """λ_k = ω_k √(ρAL⁴/EI) of the rotating cantilever at δ = Ω√(ρAL⁴/EI) (nondimensional
    beam L = EI = ρA = 1). NaN where the mode is unstable (λ² < 0)."""
    M, K, G, _ = rotating_beam_matrices(n_el)
    d2 = float(delta) ** 2
    lam2 = sla.eigh(K + d2 * (G - (M if chordwise else 0 * M)), M, eigvals_only=True, subset_by_index=[0, n_modes - 1])
    return np.where(lam2 > 0, np.sqrt(np.abs(lam2)), np.nan)


def spin_up_reference(omega_s, Ts=15.0, t_end=None, L=10.0, EI=1.4e4, rhoA=1.2, n_el=40, n_modes=10,
                      rtol=1e-10):
    """Tip deflection w(L, t) in the hub frame of the spin-up beam (Kane et al. 1987 first-order
    model above), Galerkin on the first ``n_modes`` modes of the non-rotating beam, DOP853.
    Returns (t, w_tip) on a 1 ms grid."""
    from scipy.integrate import solve_ivp
    t_end = 2 * Ts if t_end is None else t_end
    M, K, G, f = rotating_beam_matrices(n_el, L, EI, rhoA)
    _, V = sla.eigh(K, M, subset_by_index=[0, n_modes - 1])       # V.T M V = I
    k, g, s, fq = V.T @ K @ V, V.T @ G @ V, V.T @ M @ V, V.T @ f
    tip = V[-2]
    c = 2 * np.pi / Ts

    def rhs(t, y):      # hub rate and acceleration of the spin_up MotorProfile (models/trajectory.py)
        w, a = ((omega_s / Ts) * (t - np.sin(c * t) / c), (omega_s / Ts) * (1 - np.cos(c * t))) if t <= Ts else (omega_s, 0.0)
        q, qd = y[:n_modes], y[n_modes:]
        return np.r_[qd, -(k + w * w * (g - s)) @ q - a * fq]

    t = np.linspace(0.0, t_end, int(round(t_end / 1e-3)) + 1)
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(2 * n_modes), method="DOP853", t_eval=t, rtol=rtol,
                    atol=1e-12, max_step=0.05)
    return sol.t, tip @ sol.y[:n_modes]


def minimum_with_time(t, y):
    """Signed minimum of a sampled signal and its time, refined by a parabola through the three
    samples around the smallest one."""
    k = int(np.argmin(y))
    if 0 < k < len(y) - 1:
        y0, y1, y2 = y[k - 1], y[k], y[k + 1]
        den = y0 - 2 * y1 + y2
        if den > 0:
            d = 0.5 * (y0 - y2) / den
            return float(y1 - 0.25 * (y0 - y2) * d), float(t[k] + d * (t[1] - t[0]))
    return float(y[k]), float(t[k])
