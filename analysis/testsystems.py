"""Standard test systems with known Lyapunov exponents, as series generators and as
:class:`~flexchaos.analysis.benettin.DynamicalSystem` implementations.

Known largest exponents (per iteration for maps, 1/s for flows):

=====================================  =========================  =====================
system                                  parameters                 largest exponent
=====================================  =========================  =====================
logistic map                            r = 4                      ln 2 = 0.6931
Hénon map                               a = 1.4, b = 0.3           0.4192
Lorenz flow                             sigma=10, rho=28, b=8/3    0.9056
damped linear oscillator                omega_n, zeta < 1          -zeta * omega_n
linear time-varying (damped Mathieu)    stable parameters          -zeta * omega_n
quasi-periodic signal                   two incommensurate freqs   0
=====================================  =========================  =====================

The chaotic flows of :data:`FLOWS` (Lorenz at two parameter sets, two spiral-type flows, a
hyperchaotic one) are integrated by classical RK4 in pure-Python floats: every operation is one
IEEE-754 double operation in a fixed order, so a series is bit-for-bit the same on every machine
(no BLAS, no SIMD reduction, no adaptive step). Their reference exponents come from the
equations, by :func:`flow_lyapunov_spectrum` (QR on the variational equations).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from scipy.linalg import expm

LOGISTIC_LLE = math.log(2.0)
HENON_LLE = 0.41922
LORENZ_LLE = 0.9056


# ----------------------------------------------------------------------------- generators

def logistic_series(n: int, r: float = 4.0, x0: float = 0.1, transient: int = 100) -> np.ndarray:
    """Logistic map ``x <- r x (1 - x)``: ``n`` iterates after ``transient``."""
    x = float(x0)
    out = np.empty(n)
    for i in range(transient + n):
        x = r * x * (1.0 - x)
        if i >= transient:
            out[i - transient] = x
    return out


def henon_series(n: int, a: float = 1.4, b: float = 0.3, x0=(0.1, 0.1), transient: int = 100,
                 full: bool = False) -> np.ndarray:
    """Hénon map ``x <- 1 - a x^2 + y, y <- b x``: the x component (or (n, 2) if ``full``)."""
    x, y = map(float, x0)
    out = np.empty((n, 2))
    for i in range(transient + n):
        x, y = 1.0 - a * x * x + y, b * x
        if i >= transient:
            out[i - transient] = x, y
    return out if full else out[:, 0]


@dataclass(frozen=True)
class Flow:
    """A chaotic test flow: right-hand side and Jacobian (pure Python, on sequences of floats).

    ``step`` is the RK4 step used to generate series, ``dt`` the usual sampling interval,
    ``transient`` the time discarded before sampling; ``reference`` the largest exponent from
    the equations (:func:`flow_lyapunov_spectrum`: batch means over 8 consecutive,
    non-overlapping stretches of one trajectory, 8000 time units in all for the Lorenz flows and
    20 000 for the others, standard errors 0.0004-0.0016; ``benchmarks/accuracy_lyapunov.py``
    recomputes them), ``literature`` the published value, for comparison. All agree with the
    literature within 2 standard errors except Lorenz: 0.9100 +- 0.0011 against the
    high-precision 0.9056, 4 standard errors apart (not resolved; no row's verdict depends on it).
    Until 2026-12 the references came from 8 starts one sample apart, i.e. one trajectory
    shifted (the RK4 map is deterministic): their spread was no standard error, and the
    hyperchaotic reference was 6 % low (0.1050)."""

    name: str
    rhs: Callable[[Sequence[float], dict], list]
    jac: Callable[[Sequence[float], dict], list]
    params: dict
    x0: tuple
    dt: float
    step: float
    transient: float
    kind: str
    reference: float
    literature: float
    source: str


def _lorenz_f(s, p):
    x, y, z = s
    return [p["sigma"] * (y - x), x * (p["rho"] - z) - y, x * y - p["beta"] * z]


def _lorenz_j(s, p):
    x, y, z = s
    return [[-p["sigma"], p["sigma"], 0.0], [p["rho"] - z, -1.0, -x], [y, x, -p["beta"]]]


def _rossler_f(s, p):
    x, y, z = s
    return [-y - z, x + p["a"] * y, p["b"] + z * (x - p["c"])]


def _rossler_j(s, p):
    x, y, z = s
    return [[0.0, -1.0, -1.0], [1.0, p["a"], 0.0], [z, 0.0, x - p["c"]]]


def _sprott_jerk_f(s, p):
    """Sprott's simplest dissipative jerk flow, x''' + A x'' - (x')^2 + x = 0."""
    x, y, z = s
    return [y, z, -p["A"] * z + y * y - x]


def _sprott_jerk_j(s, p):
    x, y, z = s
    return [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 2.0 * y, -p["A"]]]


def _rossler4_f(s, p):
    """Rössler's (1979) hyperchaotic flow."""
    x, y, z, w = s
    return [-y - z, x + p["a"] * y + w, p["b"] + x * z, -p["c"] * z + p["d"] * w]


def _rossler4_j(s, p):
    x, y, z, w = s
    return [[0.0, -1.0, -1.0, 0.0], [1.0, p["a"], 0.0, 1.0], [z, 0.0, x, 0.0],
            [0.0, 0.0, -p["c"], p["d"]]]


#: the chaotic flows of the accuracy table (docs/analysis.md); on the "spiral" flows the
#: divergence curve oscillates at the mean period
FLOWS: dict[str, Flow] = {f.name: f for f in (
    Flow("lorenz", _lorenz_f, _lorenz_j, {"sigma": 10.0, "rho": 28.0, "beta": 8.0 / 3.0},
         (1.0, 1.0, 1.0), 0.01, 0.0025, 50.0, "Lorenz-type", 0.9100, 0.9056, "Wolf et al. 1985"),
    Flow("lorenz_wolf", _lorenz_f, _lorenz_j, {"sigma": 16.0, "rho": 45.92, "beta": 4.0},
         (1.0, 1.0, 1.0), 0.01, 0.0025, 50.0, "Lorenz-type", 1.5054, 1.50, "Wolf et al. 1985"),
    Flow("rossler", _rossler_f, _rossler_j, {"a": 0.15, "b": 0.20, "c": 10.0},
         (1.0, 1.0, 0.0), 0.10, 0.01, 500.0, "spiral", 0.0886, 0.090, "Rosenstein et al. 1993"),
    Flow("rossler_classic", _rossler_f, _rossler_j, {"a": 0.2, "b": 0.2, "c": 5.7},
         (1.0, 1.0, 0.0), 0.10, 0.01, 500.0, "spiral", 0.0709, 0.0714, "Wolf et al. 1985"),
    Flow("sprott_jerk", _sprott_jerk_f, _sprott_jerk_j, {"A": 2.017},
         (0.0, 0.0, 1.0), 0.10, 0.01, 500.0, "spiral", 0.0558, 0.0550, "Sprott 1997"),
    Flow("rossler_hyper", _rossler4_f, _rossler4_j, {"a": 0.25, "b": 3.0, "c": 0.5, "d": 0.05},
         (-10.0, -6.0, 0.0, 10.0), 0.10, 0.005, 500.0, "hyperchaotic", 0.1117, 0.112, "Wolf et al. 1985"),
)}


def _rk4(f, p, s, h, n):
    """``n`` classical RK4 steps of size ``h`` in pure-Python floats (bit-reproducible)."""
    s = [float(v) for v in s]
    for _ in range(n):
        k1 = f(s, p)
        k2 = f([a + 0.5 * h * k for a, k in zip(s, k1)], p)
        k3 = f([a + 0.5 * h * k for a, k in zip(s, k2)], p)
        k4 = f([a + h * k for a, k in zip(s, k3)], p)
        s = [a + h / 6.0 * (b + 2.0 * c + 2.0 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4)]
    return s


def flow_series(name: str, n: int, dt: float | None = None, *, x0=None, transient: float | None = None,
                params: dict | None = None, full: bool = False) -> np.ndarray:
    """``n`` samples every ``dt`` of the flow ``FLOWS[name]`` after ``transient``, by fixed-step
    RK4 (step ``Flow.step`` or smaller, a whole number of steps per sample).

    Bit-for-bit reproducible on every IEEE-754 machine. Returns the first component, or
    ``(n, dim)`` if ``full``."""
    fl = FLOWS[name]
    p = dict(fl.params, **(params or {}))
    dt = fl.dt if dt is None else float(dt)
    sub = max(1, int(math.ceil(dt / fl.step - 1e-9)))
    h = dt / sub
    tr = fl.transient if transient is None else float(transient)
    s = _rk4(fl.rhs, p, fl.x0 if x0 is None else x0, h, int(round(tr / h)))
    out = np.empty((n, len(s)))
    for i in range(n):
        out[i] = s
        s = _rk4(fl.rhs, p, s, h, sub)
    if not np.all(np.isfinite(out)):
        raise FloatingPointError(f"flow {name!r} left the attractor (params {p})")
    return out if full else out[:, 0]


def flow_lyapunov_spectrum(name: str, *, t_total: float = 2000.0, t_transient: float = 100.0,
                           h: float | None = None, renorm: float = 0.2, params: dict | None = None,
                           x0=None, t_align: float = 20.0) -> np.ndarray:
    """The Lyapunov spectrum of ``FLOWS[name]`` from its equations: RK4 on the flow and its
    variational equations, Gram-Schmidt (QR) every ``renorm`` time units (Benettin et al. 1980;
    Shimada & Nagashima 1979). The first ``t_align`` time units only align the tangent vectors
    with the Lyapunov directions (started from the identity they stretch faster at first: about
    +1 % on a Lorenz run of 500 time units) and are not counted. Returns the exponents, largest
    first [1/time]."""
    fl = FLOWS[name]
    p = dict(fl.params, **(params or {}))
    h = fl.step if h is None else h
    s = np.array(_rk4(fl.rhs, p, fl.x0 if x0 is None else x0, h, int(round(t_transient / h))))
    dim = s.size
    q = np.eye(dim)
    n_sub = max(1, int(round(renorm / h)))
    n_ren = max(1, int(round(t_total / (n_sub * h))))
    n_skip = int(round(t_align / (n_sub * h)))
    acc = np.zeros(dim)

    def f(y):
        return np.asarray(fl.rhs(y, p))

    def jac(y):
        return np.asarray(fl.jac(y, p))

    for k in range(n_skip + n_ren):
        for _ in range(n_sub):
            k1, m1 = f(s), jac(s) @ q
            s2 = s + 0.5 * h * k1
            k2, m2 = f(s2), jac(s2) @ (q + 0.5 * h * m1)
            s3 = s + 0.5 * h * k2
            k3, m3 = f(s3), jac(s3) @ (q + 0.5 * h * m2)
            s4 = s + h * k3
            k4, m4 = f(s4), jac(s4) @ (q + h * m3)
            s = s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            q = q + h / 6.0 * (m1 + 2 * m2 + 2 * m3 + m4)
        q, r = np.linalg.qr(q)
        d = np.diag(r)
        q = q * np.sign(d)
        if k >= n_skip:
            acc += np.log(np.abs(d))
    return np.sort(acc / (n_ren * n_sub * h))[::-1]


def lorenz_series(n: int, dt: float = 0.01, *, sigma: float = 10.0, rho: float = 28.0,
                  beta: float = 8.0 / 3.0, x0=(1.0, 1.0, 1.0), transient: float = 50.0,
                  full: bool = False) -> np.ndarray:
    """Lorenz flow sampled every ``dt`` after ``transient`` (fixed-step RK4, see :func:`flow_series`).

    Returns the x component, or ``(n, 3)`` if ``full``."""
    return flow_series("lorenz", n, dt, x0=x0, transient=transient, full=full,
                       params={"sigma": sigma, "rho": rho, "beta": beta})


def regular_controls(n: int = 5000, dt: float = 0.01, seed: int = 7) -> dict[str, np.ndarray]:
    """The regular (non-chaotic) series on which an estimator must find no divergence: periodic,
    quasi-periodic, a damped driven linear oscillator, stable and forced Mathieu equations, and
    two of them with noise (seeded)."""
    rng = np.random.default_rng(seed)
    return {
        "periodic (two commensurate tones)": periodic_series(n, dt, (1.0, 3.0), (1.0, 0.5)),
        "periodic, f incommensurate with dt": periodic_series(n, dt, (1.013,)),
        "quasi-periodic (golden ratio)": quasiperiodic_series(n, dt),
        "damped driven linear oscillator": damped_driven_oscillator_series(n, dt, x0=(5.0, 0.0)),
        "stable Mathieu (linear, periodic coefficients)": mathieu_series(n, dt),
        "forced damped Mathieu": mathieu_series(n, dt, zeta=0.01, forcing=20.0),
        "periodic + 2 % noise": periodic_series(n, dt, (1.0,)) + 0.02 * rng.standard_normal(n),
        "quasi-periodic + 5 % noise": quasiperiodic_series(n, dt) + 0.05 * rng.standard_normal(n),
    }


def duffing_stroboscopic(n: int, gamma: float = 0.5, *, delta: float = 0.3, omega: float = 1.2,
                         steps_per_period: int = 200, transient_periods: int = 100,
                         x0=(1.0, 0.0)) -> np.ndarray:
    """Forced double-well Duffing oscillator ``x'' + delta x' - x + x^3 = gamma cos(omega t)``
    sampled once per forcing period (the stroboscopic map), ``n`` samples of x after
    ``transient_periods``. Pure-Python RK4, bit-reproducible. gamma = 0.5 (delta = 0.3,
    omega = 1.2) is the classical chaotic case (Guckenheimer & Holmes); gamma = 0.2 settles on a
    periodic orbit. A periodically forced system like the robot, for the 0-1 test's
    ``subsample="period"``."""
    h = 2 * math.pi / omega / steps_per_period
    x, v = map(float, x0)
    out = np.empty(n)

    def f(t, x, v):
        return v, gamma * math.cos(omega * t) - delta * v + x - x * x * x

    t = 0.0
    for k in range(transient_periods + n):
        for i in range(steps_per_period):
            t = (k * steps_per_period + i) * h
            a1, b1 = f(t, x, v)
            a2, b2 = f(t + 0.5 * h, x + 0.5 * h * a1, v + 0.5 * h * b1)
            a3, b3 = f(t + 0.5 * h, x + 0.5 * h * a2, v + 0.5 * h * b2)
            a4, b4 = f(t + h, x + h * a3, v + h * b3)
            x += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            v += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        if k >= transient_periods:
            out[k - transient_periods] = x
    return out


def stochastic_controls(n: int = 5000, seed: int = 0) -> dict[str, np.ndarray]:
    """Linear stochastic series (no deterministic dynamics at all), sampled at unit interval:
    first-order autoregressive (red) noise at three correlation times, a noise-driven damped
    oscillator (second-order autoregressive, period about 63 samples) and a random walk. Their
    nearest neighbours separate as the noise accumulates, so a divergence curve can rise as a
    chaotic one does; the surrogate test's linear-Gaussian null is true for every one of them."""
    rng = np.random.default_rng(seed)

    def ar(coefs):
        e = rng.standard_normal(n + 1000)
        x = np.zeros(n + 1000)
        for i in range(len(coefs), x.size):
            x[i] = sum(c * x[i - 1 - k] for k, c in enumerate(coefs)) + e[i]
        return x[1000:]               # the first 1000 samples: the start-up transient
    return {
        "red noise, AR(1) phi = 0.9": ar((0.9,)),
        "red noise, AR(1) phi = 0.99": ar((0.99,)),
        "red noise, AR(1) phi = 0.999": ar((0.999,)),
        "noise-driven damped oscillator, AR(2)": ar((2 * 0.99 * math.cos(0.1), -0.99 ** 2)),
        "random walk": np.cumsum(rng.standard_normal(n)),
    }


def periodic_series(n: int, dt: float, freqs=(1.0,), amps=None, phases=None) -> np.ndarray:
    """Sum of sinusoids (periodic when the frequencies are commensurate)."""
    t = np.arange(n) * dt
    amps = np.ones(len(freqs)) if amps is None else amps
    phases = np.zeros(len(freqs)) if phases is None else phases
    return sum(a * np.sin(2 * np.pi * f * t + p) for f, a, p in zip(freqs, amps, phases))


def quasiperiodic_series(n: int, dt: float, f1: float = 1.0, f2: float = (1 + 5 ** 0.5) / 2,
                         a2: float = 0.6) -> np.ndarray:
    """``sin(2 pi f1 t) + a2 sin(2 pi f2 t)`` with incommensurate f1, f2 (golden ratio)."""
    return periodic_series(n, dt, (f1, f2), (1.0, a2), (0.0, 0.3))


def damped_driven_oscillator_series(n: int, dt: float, *, omega_n: float = 2 * np.pi, zeta: float = 0.05,
                                    forcing=((1.0, 0.37), (0.5, 0.61)), x0=(1.0, 0.0),
                                    transient: float = 0.0, full: bool = False) -> np.ndarray:
    """Linear oscillator ``x'' + 2 zeta wn x' + wn^2 x = sum A cos(2 pi f t)`` (exact solution
    by superposition of the free decay and the steady-state responses). ``forcing`` is a list of
    (amplitude, frequency [Hz]) pairs; default two incommensurate harmonics (quasi-periodic)."""
    t = np.arange(n) * dt + transient
    x = np.zeros(n)
    v = np.zeros(n)
    x_p0 = v_p0 = 0.0
    for amp, f in forcing:
        w = 2 * np.pi * f
        h = amp / (omega_n ** 2 - w ** 2 + 2j * zeta * omega_n * w)
        x += np.real(h * np.exp(1j * w * t))
        v += np.real(1j * w * h * np.exp(1j * w * t))
        x_p0 += np.real(h)
        v_p0 += np.real(1j * w * h)
    # free response with the remaining initial condition at t = 0
    sys = DampedOscillator(omega_n, zeta, state=(x0[0] - x_p0, x0[1] - v_p0))
    a = sys.matrix()
    phi = expm(a * transient) @ sys.get_state()
    step = expm(a * dt)
    free = np.empty((n, 2))
    for i in range(n):
        free[i] = phi
        phi = step @ phi
    x += free[:, 0]
    v += free[:, 1]
    return np.column_stack([x, v]) if full else x


def mathieu_series(n: int, dt: float, *, omega_n: float = 2 * np.pi, zeta: float = 0.0,
                   eps: float = 0.3, Omega: float = 2 * np.pi * 0.71, x0=(1.0, 0.0),
                   transient: float = 0.0, forcing: float = 0.0, full: bool = False) -> np.ndarray:
    """Linear time-varying oscillator ``x'' + 2 zeta wn x' + wn^2 (1 + eps cos(Omega t)) x = F cos(Omega t)``.

    The defaults (eps = 0.3, Omega/wn = 0.71) lie in a stable region of the Mathieu chart:
    the response is quasi-periodic and its exponents are ``-zeta * wn``."""
    sys = MathieuOscillator(omega_n, zeta, eps, Omega, forcing=forcing, state=(x0[0], x0[1], 0.0),
                            h=min(dt, 2 * np.pi / max(omega_n, Omega) / 50))
    if transient > 0:
        sys.advance(transient)
    out = np.empty((n, 2))
    for i in range(n):
        out[i] = sys.get_state()[:2]
        sys.advance(dt)
    return out if full else out[:, 0]


# ------------------------------------------------------------------ Benettin systems

class LogisticMap:
    """Logistic map as a :class:`DynamicalSystem`; one iteration per unit of time."""

    def __init__(self, r: float = 4.0, x0: float = 0.3):
        self.r = r
        self.x = float(x0)

    def get_state(self):
        return np.array([self.x])

    def set_state(self, state):
        self.x = float(state[0])

    def advance(self, duration):
        for _ in range(int(round(duration))):
            self.x = self.r * self.x * (1.0 - self.x)


class HenonMap:
    """Hénon map as a :class:`DynamicalSystem`; one iteration per unit of time."""

    def __init__(self, a: float = 1.4, b: float = 0.3, state=(0.1, 0.1)):
        self.a, self.b = a, b
        self.s = np.array(state, dtype=float)

    def get_state(self):
        return self.s.copy()

    def set_state(self, state):
        self.s = np.array(state, dtype=float)

    def advance(self, duration):
        x, y = self.s
        for _ in range(int(round(duration))):
            x, y = 1.0 - self.a * x * x + y, self.b * x
        self.s = np.array([x, y])


class LorenzSystem:
    """Lorenz flow, classical RK4 with fixed step ``h`` (pure-Python floats: fast for 3 states)."""

    def __init__(self, sigma: float = 10.0, rho: float = 28.0, beta: float = 8.0 / 3.0,
                 state=(1.0, 1.0, 1.0), h: float = 0.005):
        self.p = (sigma, rho, beta)
        self.s = tuple(float(v) for v in state)
        self.h = h

    def get_state(self):
        return np.array(self.s)

    def set_state(self, state):
        self.s = tuple(float(v) for v in state)

    def advance(self, duration):
        sg, rh, bt = self.p
        n = max(1, int(round(duration / self.h)))
        h = duration / n
        x, y, z = self.s
        for _ in range(n):
            k1x, k1y, k1z = sg * (y - x), x * (rh - z) - y, x * y - bt * z
            x2, y2, z2 = x + 0.5 * h * k1x, y + 0.5 * h * k1y, z + 0.5 * h * k1z
            k2x, k2y, k2z = sg * (y2 - x2), x2 * (rh - z2) - y2, x2 * y2 - bt * z2
            x3, y3, z3 = x + 0.5 * h * k2x, y + 0.5 * h * k2y, z + 0.5 * h * k2z
            k3x, k3y, k3z = sg * (y3 - x3), x3 * (rh - z3) - y3, x3 * y3 - bt * z3
            x4, y4, z4 = x + h * k3x, y + h * k3y, z + h * k3z
            k4x, k4y, k4z = sg * (y4 - x4), x4 * (rh - z4) - y4, x4 * y4 - bt * z4
            x += h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x)
            y += h / 6.0 * (k1y + 2 * k2y + 2 * k3y + k4y)
            z += h / 6.0 * (k1z + 2 * k2z + 2 * k3z + k4z)
        self.s = (x, y, z)


class DampedOscillator:
    """``x'' + 2 zeta wn x' + wn^2 x = 0``, advanced exactly by the matrix exponential.

    Both Lyapunov exponents equal ``-zeta * wn`` for ``zeta < 1``. ``state_weights`` gives the
    energy-like norm (velocity divided by wn)."""

    def __init__(self, omega_n: float = 2 * np.pi, zeta: float = 0.05, state=(1.0, 0.0)):
        self.omega_n, self.zeta = float(omega_n), float(zeta)
        self.s = np.array(state, dtype=float)
        self._cache: dict[float, np.ndarray] = {}

    def matrix(self):
        wn, z = self.omega_n, self.zeta
        return np.array([[0.0, 1.0], [-wn * wn, -2 * z * wn]])

    def get_state(self):
        return self.s.copy()

    def set_state(self, state):
        self.s = np.array(state, dtype=float)

    def advance(self, duration):
        key = float(duration)
        if key not in self._cache:
            self._cache[key] = expm(self.matrix() * key)
        self.s = self._cache[key] @ self.s

    def state_weights(self):
        return np.array([1.0, 1.0 / self.omega_n])


class MathieuOscillator:
    """Damped (optionally forced) Mathieu oscillator with time in the state: ``[x, v, t]``.

    ``perturbation_basis`` excludes the time component (a perturbation of the clock is not
    admissible) — a small model of the constraint nullspace the robot backends provide.
    Integrated by RK4 with step ``h``."""

    def __init__(self, omega_n=2 * np.pi, zeta=0.02, eps=0.3, Omega=2 * np.pi * 0.71, *,
                 forcing: float = 0.0, state=(1.0, 0.0, 0.0), h: float = 0.002):
        self.wn, self.zeta, self.eps, self.Om, self.F = omega_n, zeta, eps, Omega, forcing
        self.s = np.array(state, dtype=float)
        self.h = h

    def _f(self, x, v, t):
        wn = self.wn
        return v, (self.F * math.cos(self.Om * t) - 2 * self.zeta * wn * v
                   - wn * wn * (1 + self.eps * math.cos(self.Om * t)) * x)

    def get_state(self):
        return self.s.copy()

    def set_state(self, state):
        self.s = np.array(state, dtype=float)

    def advance(self, duration):
        n = max(1, int(round(duration / self.h)))
        h = duration / n
        x, v, t = map(float, self.s)
        f = self._f
        for _ in range(n):
            a1, b1 = f(x, v, t)
            a2, b2 = f(x + 0.5 * h * a1, v + 0.5 * h * b1, t + 0.5 * h)
            a3, b3 = f(x + 0.5 * h * a2, v + 0.5 * h * b2, t + 0.5 * h)
            a4, b4 = f(x + h * a3, v + h * b3, t + h)
            x += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            v += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
            t += h
        self.s = np.array([x, v, t])

    def perturbation_basis(self):
        return np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])

    def state_weights(self):
        return np.array([1.0, 1.0 / self.wn, 1.0])


# ------------------------------------------------------------ demo sweep point (tests, benchmark)

def demo_point(params: dict, seed: int) -> dict:
    """A small, picklable sweep function: Benettin exponent of the logistic map at ``r``.

    ``params``: ``r`` (map parameter), ``n`` (iterations, default 2000, the CPU cost), optional
    ``sleep`` [s] (to make a point slow), ``fail`` (raise ValueError) and ``log_dir`` (touch a
    file per computation, so tests can count what was computed). The seed drives the initial
    condition, so the result depends on it (and on nothing else)."""
    import os
    import time
    if params.get("log_dir"):
        open(os.path.join(params["log_dir"], f"{params['r']:.6f}-{os.getpid()}-{time.time_ns()}"), "w").close()
    if params.get("fail"):
        raise ValueError(f"asked to fail at r = {params['r']}")
    if params.get("sleep"):
        time.sleep(params["sleep"])
    from .benettin import benettin_lle
    rng = np.random.default_rng(seed)
    x0 = float(rng.uniform(0.1, 0.9))
    res = benettin_lle(LogisticMap(params["r"], x0), d0=1e-9, renorm_interval=1,
                       n_renorm=int(params.get("n", 2000)), t_transient=100, seed=seed)
    return {"r": params["r"], "x0": x0, "lle": res.exponent}
