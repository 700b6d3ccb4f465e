"""Floquet analysis of the fe model: the exact monodromy matrix of Eq. (23) over one period.

With the rigid motion prescribed, Eq. (23) is linear in U with T-periodic coefficients (T = 2π/ω
on the circle), so the difference of two trajectories obeys the unforced equation
M(t)Ü + C(t)U̇ + K(t)U = 0 and the monodromy matrix Φ (2n × 2n, state (U, U̇)) holds the whole
story: every trajectory's Lyapunov exponents are ln|μ|/T of its eigenvalues μ. Φ is computed by
carrying the 2n columns of the identity through one period with the run's own Newmark step
(:func:`.kernels.newmark_block`: one factorisation per step for all columns), so it is the
exact monodromy of the discrete scheme the runs use.

The step must be fine: average-acceleration Newmark has |R(hλ)| → 1 for |hλ| → ∞, so the stiff
axial (and heavily stiffness-damped) modes, whose hλ is large, are left almost undamped by the
scheme and show up as spurious multipliers near 1 (at dt = 0.01 s they dominate the spectrum).
``MAX_DT`` = 1e-3 s is refused beyond; the period is split into a whole number of steps."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ...analysis.floquet import floquet_from_monodromy, unwrap_frequencies
from ...errors import FlexchaosError, SimulationError
from . import kernels

MAX_DT = 1e-3


def default_dt(sim) -> float:
    """The Floquet step when none is given: the model's own dt, at most MAX_DT (a model whose
    dynamics needs a finer step than MAX_DT, e.g. a fast crank, gets that step here too)."""
    return min(float(sim.model.solver.dt), MAX_DT)


def period_steps(period: float, dt: float | None = None, steps: int | None = None,
                 max_dt: float = MAX_DT) -> int:
    """Steps per period: ``steps`` if given, else the fewest with T/k ≤ ``dt`` (default MAX_DT);
    refused if the step T/k exceeds ``max_dt``."""
    if steps is not None:
        k = int(steps)
        if k < 1:
            raise FlexchaosError(f"fe floquet: steps per period must be >= 1, got {steps}")
    else:
        dt = MAX_DT if dt is None else float(dt)
        if not (math.isfinite(dt) and dt > 0):
            raise FlexchaosError(f"fe floquet: dt must be a positive number, got {dt}")
        k = max(1, math.ceil(period / dt - 1e-9))
    if period / k > max_dt * (1 + 1e-9):
        raise FlexchaosError(
            f"fe floquet: the step T/k = {period / k:.4g} s is coarser than {max_dt:g} s: average-acceleration Newmark "
            f"leaves the stiff axial modes almost undamped at such steps and they give spurious multipliers near 1 "
            f"(at 0.01 s they dominate the spectrum); use dt <= {max_dt:g} s")
    return k


def n_factors(period: float, n_dof: int, max_size: int = 1000, part: float = 0.5) -> int:
    """How many parts of the period to keep as separate factors: one per ``part`` seconds, at most
    as many as keep the block-cyclic matrix within ``max_size`` rows."""
    return int(max(1, min(math.ceil(period / part - 1e-9), max_size // (2 * n_dof))))


def monodromy(sim, *, radius=None, omega=None, dt=None, steps=None, max_dt: float = MAX_DT, factors: int = 1):
    """(Φ, T, k): the monodromy matrix of the unforced Eq. (23) over one period T = 2π/ω in k
    Newmark steps, starting at t = 0 (the start of the circle). With ``factors`` = m > 1, Φ is the
    list of the m factors over consecutive parts of the period (Φ = Φ_m ⋯ Φ_1), each started from
    the identity."""
    traj = sim.model.trajectory
    w = float(getattr(traj, "omega", 0.0) if omega is None else omega)
    if not (math.isfinite(w) and w > 0):
        raise FlexchaosError(f"fe floquet: needs a circle trajectory with omega > 0 (got omega = {omega})")
    T = 2 * math.pi / w
    k = period_steps(T, default_dt(sim) if dt is None else dt, steps, max_dt)
    settings = sim.run_settings(radius=radius, omega=w, t_end=T, dt=T / k, method="newmark")
    _, phi, _, acc = sim.prepare(settings)
    if phi.shape[0] != k + 1:
        raise SimulationError(f"fe floquet: pose grid has {phi.shape[0]} points, expected {k + 1}")
    n = sim.n_dof
    cphi, sphi = np.ascontiguousarray(np.cos(phi)), np.ascontiguousarray(np.sin(phi))
    s = sim.model.solver
    m = int(max(1, min(factors, k)))
    bounds = np.linspace(0, k, m + 1).round().astype(int)
    out = []
    for k0, k1 in zip(bounds[:-1], bounds[1:]):
        U = np.ascontiguousarray(np.hstack([np.eye(n), np.zeros((n, n))]))
        V = np.ascontiguousarray(np.hstack([np.zeros((n, n)), np.eye(n)]))
        M, K, _ = kernels.assemble_pose(sim.mesh, cphi[k0], sphi[k0], acc[k0], sim.g, sim.geometric)
        A = np.ascontiguousarray(np.linalg.solve(M, -(sim.alpha * M + sim.beta * K) @ V - K @ U))
        status = kernels.newmark_block(*sim._args(), cphi, sphi, acc, sim.g[0], sim.g[1], sim.alpha, sim.beta, T / k,
                                       s.newmark_beta, s.newmark_gamma, int(k0), int(k1), U, V, A)
        if status != kernels.OK:
            raise SimulationError(f"fe floquet: the effective matrix lost definiteness at step {status} of {k}")
        out.append(np.vstack([U, V]))
    return (out[0] if factors == 1 else out), T, k


def floquet(sim, *, radius=None, omega=None, dt=None, steps=None, max_dt: float = MAX_DT, factors=None):
    """:class:`~flexchaos.analysis.floquet.FloquetResult` of the fe model at (R, ω). Frequencies
    are unwrapped (they are known modulo 1/T) to the representative nearest the frequency that
    the Rayleigh damping assigns to each exponent, −(α + βω²)/2 = ln|μ|/T. ``factors`` (default:
    :func:`n_factors`) splits the period for the block-cyclic eigenvalues, which resolve the
    strongly damped part of the spectrum that Φ's rounding hides."""
    T = 2 * math.pi / float(getattr(sim.model.trajectory, "omega", 1.0) if omega is None else omega)
    phi, T, k = monodromy(sim, radius=radius, omega=omega, dt=dt, steps=steps, max_dt=max_dt,
                          factors=n_factors(T, sim.n_dof) if factors is None else factors)
    res = floquet_from_monodromy(phi, T, n_steps=k, info={"backend": "fe", "dt": T / k, "n_dof": sim.n_dof,
                                                            "radius": radius, "omega": 2 * math.pi / T})
    notes = res.notes
    if sim.beta > 0:
        w2 = (-2 * res.exponents - sim.alpha) / sim.beta
        ref = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
        res = dataclasses.replace(res, frequencies_hz=unwrap_frequencies(res.frequencies_hz, T, ref),
                                  notes=notes + ("frequencies unwrapped (modulo 1/T) to the representative nearest "
                                                 "the frequency whose Rayleigh damping gives the exponent",))
    return res


LONG_PERIOD = 8.0     # [s] periods from which one pair of columns is enough for the map


def largest_exponent(sim, *, radius=None, omega=None, dt=None, n_dirs: int | None = None, warmup: float = 2.0,
                     damping_scale: float = 1.0, track_frequency: bool = False) -> dict:
    """The leading Floquet exponents at (R, ω) at a fraction of :func:`monodromy`'s cost, for maps.

    A block of ``n_dirs`` columns (the lowest frozen modes at the start pose, as displacements and
    as rates) is carried through ``warmup`` seconds, which filters out everything that decays
    much faster than the leading modes, then orthonormalised and carried through one period
    from there; the Ritz values of that period map (a monodromy matrix too: same multipliers)
    estimate the leading multipliers. ``n_dirs`` defaults to 4 (two mode pairs), or 2 for periods
    of at least ``LONG_PERIOD`` seconds, over which the second pair has decayed relative to the first by
    e^(−0.18 T) ≤ 0.24 per period (measured: 1e-5 relative or better). ``damping_scale`` multiplies both Rayleigh coefficients
    (ζ scales with it), for tongue-closure studies. Returns ``{"largest_exponent",
    "exponents" (the Ritz exponents, descending), "frequencies_hz", "period", "n_steps", "damping_scale"}``.

    ``track_frequency``: the leading multiplier's phase gives its frequency only modulo 1/T (and up
    to sign); with this flag the leading Floquet mode v = Qy (y the Ritz vector) is carried
    through the period once more in chunks of at most 0.02 s, and the unwrapped phase of its
    projection on itself, ⟨v, x(t)⟩, counts the whole turns: ``frequency_tracked_hz`` is then the
    mean rate of phase advance over the period (unambiguous while the mode's shape does not turn
    through a whole cycle relative to itself within a period)."""
    import scipy.linalg as sla
    traj = sim.model.trajectory
    w = float(getattr(traj, "omega", 0.0) if omega is None else omega)
    if not (math.isfinite(w) and w > 0):
        raise FlexchaosError(f"fe floquet: needs a circle trajectory with omega > 0 (got omega = {omega})")
    T = 2 * math.pi / w
    k = period_steps(T, default_dt(sim) if dt is None else dt)
    h = T / k
    if n_dirs is None:
        n_dirs = 2 if T >= LONG_PERIOD else 4
    kw = int(math.ceil(warmup / h - 1e-9)) if warmup > 0 else 0
    settings = sim.run_settings(radius=radius, omega=w, t_end=(kw + k) * h, dt=h, method="newmark")
    _, phi, _, acc = sim.prepare(settings)
    cphi, sphi = np.ascontiguousarray(np.cos(phi)), np.ascontiguousarray(np.sin(phi))
    alpha, beta = sim.alpha * damping_scale, sim.beta * damping_scale
    s = sim.model.solver
    n, p2 = sim.n_dof, max(1, int(n_dirs) // 2)
    M, K, _ = kernels.assemble_pose(sim.mesh, cphi[0], sphi[0], acc[0], sim.g, sim.geometric)
    w2, vec = sla.eigh(K, M, subset_by_index=[0, p2 - 1])
    w1 = math.sqrt(max(w2[0], 1e-12))
    wts = np.r_[np.ones(n), np.full(n, 1.0 / w1)]

    def run(U, V, k0, k1):
        U, V = np.array(U, order="C"), np.array(V, order="C")       # copies: the kernel works in place
        Mk, Kk, _ = kernels.assemble_pose(sim.mesh, cphi[k0], sphi[k0], acc[k0], sim.g, sim.geometric)
        A = np.ascontiguousarray(np.linalg.solve(Mk, -(alpha * Mk + beta * Kk) @ V - Kk @ U))
        status = kernels.newmark_block(*sim._args(), cphi, sphi, acc, sim.g[0], sim.g[1], alpha, beta, h,
                                       s.newmark_beta, s.newmark_gamma, k0, k1, U, V, A)
        if status != kernels.OK:
            raise SimulationError(f"fe floquet: the effective matrix lost definiteness at step {status}")
        return np.vstack([U, V])

    def run_tracked(X, k0, k1, chunk=0.02):
        """States of the columns of X at the chunk boundaries from k0 to k1 (list of 2n × p)."""
        U, V = np.array(X[:n], order="C"), np.array(X[n:], order="C")
        Mk, Kk, _ = kernels.assemble_pose(sim.mesh, cphi[k0], sphi[k0], acc[k0], sim.g, sim.geometric)
        A = np.ascontiguousarray(np.linalg.solve(Mk, -(alpha * Mk + beta * Kk) @ V - Kk @ U))
        step = max(1, int(chunk / h))
        states = [np.vstack([U, V])]
        for a in range(k0, k1, step):
            b = min(k1, a + step)
            status = kernels.newmark_block(*sim._args(), cphi, sphi, acc, sim.g[0], sim.g[1], alpha, beta, h,
                                           s.newmark_beta, s.newmark_gamma, a, b, U, V, A)
            if status != kernels.OK:
                raise SimulationError(f"fe floquet: the effective matrix lost definiteness at step {status}")
            states.append(np.vstack([U, V]))
        return states

    def orth(X):
        q, r = np.linalg.qr(wts[:, None] * X)
        return q / wts[:, None]

    X = np.hstack([np.vstack([vec, np.zeros_like(vec)]), np.vstack([np.zeros_like(vec), w1 * vec])])
    if kw:
        X = run(X[:n], X[n:], 0, kw)
    Q = orth(X)
    PQ = run(Q[:n], Q[n:], kw, kw + k)
    H = (wts[:, None] * Q).T @ (wts[:, None] * PQ)
    mu, Y = np.linalg.eig(H)
    order = np.argsort(-np.abs(mu), kind="stable")
    mu, Y = mu[order], Y[:, order]
    ex = np.log(np.abs(mu)) / T
    f = np.abs(np.angle(mu)) / (2 * np.pi * T)
    if beta > 0:          # unwrapped as in floquet(): the frequency whose Rayleigh damping gives the exponent
        f = unwrap_frequencies(f, T, np.sqrt(np.clip((-2 * ex - alpha) / beta, 0.0, None)) / (2 * np.pi))
    tracked = None
    if track_frequency:
        v = Q @ Y[:, 0]
        if v.imag.any():
            Xr = run_tracked(np.c_[v.real, v.imag], kw, kw + k)
            c = np.array([np.vdot(wts * v, wts * (x[:, 0] + 1j * x[:, 1])) for x in Xr])
            turns = np.unwrap(np.angle(c))
            tracked = float(abs(turns[-1] - turns[0]) / (2 * np.pi * T))
    return {"largest_exponent": float(ex[0]), "exponents": [float(e) for e in ex],
            "frequencies_hz": [float(v) for v in f], "frequency_tracked_hz": tracked, "period": T, "n_steps": k,
            "warmup": kw * h, "n_dirs": 2 * p2, "damping_scale": float(damping_scale),
            "radius": radius, "omega": w}
