"""An independent reference for the slider-crank with a clearance in the rod–slider pin.

The mechanism of ``models/clearance_slider_crank.yaml`` (Flores & Ambrósio 2004) written as a small
ODE, the ground truth beside the backends (as Floquet is for the linear robot model):

* the crank turns at constant speed ω, its pin at ``A(t) = a (cos(θ0 + ωt), sin(θ0 + ωt))``;
* the rigid rod hinges ideally on A; its angle φ is free (centre of mass at distance ``d`` from A,
  inertia ``J`` about it); its far end is the journal ``r_J = A + L (cos φ, sin φ)``;
* the slider block (mass ``m_s``, the bearing) translates on the x axis: position ``x_s``;
* the journal centre relative to the bearing, ``e = r_J − (x_s, 0)``, moves freely inside the
  clearance circle and meets its wall through the contact-force law of ``backends/contact.py``
  (Lankarani–Nikravesh or Flores hysteresis, no adhesion, regularised Coulomb friction with the
  rod's rotation in the slip; the law's constants come from :class:`ContactLaw`).

Equations (Lagrange, the crank's motion prescribed): with ``u = (cos φ, sin φ)``, ``u⊥ = (−sin φ, cos φ)``,
``f`` the contact force on the journal and ``τ`` its moment on the rod,

    (J + m_r d²) φ̈ = L f·u⊥ + d m_r g·u⊥ − m_r d u⊥·Ä + τ,        m_s ẍ_s = −f_x + m_s g_x.

State ``(φ, x_s, φ̇, ẋ_s)``; the hybrid part is the impact's approach velocity v⁻ (kept from the
moment the penetration δ = |e| − c crosses zero). The integrator is an adaptive Dormand–Prince
5(4) scheme, compiled with numba, that **locates every contact start and end** (regula falsi on the
step length to |δ| ≤ 1e-9 c): v⁻ is the penetration rate at the located start (not a step's guess),
and each impact is recorded with its approach and separation speeds and its peak force. Steps
are capped at ``h_max`` (default T/2000) so that no grazing contact deeper than about 1e-4 c is
stepped over.

This is not a backend: it knows this one mechanism and is used by ``flexchaos bench --case
clearance_slider_crank`` and the tests (``tests/test_clearance_reference.py``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from ...backends.contact import APPROACH_FLOOR, ContactLaw

# parameter vector layout (numba functions take one float array)
_A, _L, _D, _MR, _IA, _MS, _GX, _GY, _W, _TH0, _C, _K, _N, _CHI, _MU, _VREG, _RJ = range(17)


@njit(cache=True)
def _contact(t, y, p, vminus):
    """Journal offset e, penetration δ and its rate, normal force, force on the journal (fx, fy)
    and the moment on the rod."""
    a, L, w, th0 = p[_A], p[_L], p[_W], p[_TH0]
    th = th0 + w * t
    cp, sp = math.cos(y[0]), math.sin(y[0])
    ex = a * math.cos(th) + L * cp - y[1]
    ey = a * math.sin(th) + L * sp
    vx = -a * w * math.sin(th) - L * sp * y[2] - y[3]
    vy = a * w * math.cos(th) + L * cp * y[2]
    dist = math.sqrt(ex * ex + ey * ey)
    c = p[_C]
    delta = dist - c
    if dist > 0.0:
        nx, ny = ex / dist, ey / dist
    else:
        nx, ny = 1.0, 0.0
    rate = nx * vx + ny * vy
    if delta <= 0.0:
        return ex, ey, delta, rate, 0.0, 0.0, 0.0, 0.0
    v = max(vminus, APPROACH_FLOOR)
    elastic = p[_K] * delta ** p[_N]
    fn = elastic * (1.0 + p[_CHI] * rate / v)
    if fn <= 0.0:
        return ex, ey, delta, rate, 0.0, 0.0, 0.0, 0.0
    tx, ty = -ny, nx
    slip = vx * tx + vy * ty + p[_RJ] * y[2]          # the bearing (slider) does not rotate
    ft = 0.0
    if p[_MU] > 0.0:
        s = slip / p[_VREG]
        if s > 1.0:
            s = 1.0
        elif s < -1.0:
            s = -1.0
        ft = p[_MU] * s * fn
    fx = -fn * nx - ft * tx
    fy = -fn * ny - ft * ty
    tau = -p[_RJ] * ft
    return ex, ey, delta, rate, fn, fx, fy, tau


@njit(cache=True)
def _rhs(t, y, p, vminus, out):
    ex, ey, delta, rate, fn, fx, fy, tau = _contact(t, y, p, vminus)
    th = p[_TH0] + p[_W] * t
    w2a = p[_A] * p[_W] * p[_W]
    aax, aay = -w2a * math.cos(th), -w2a * math.sin(th)       # crank-pin acceleration
    px, py = -math.sin(y[0]), math.cos(y[0])                  # u_perp
    L, d, mr = p[_L], p[_D], p[_MR]
    out[0] = y[2]
    out[1] = y[3]
    out[2] = (L * (fx * px + fy * py) + d * mr * (p[_GX] * px + p[_GY] * py)
              - mr * d * (px * aax + py * aay) + tau) / p[_IA]
    out[3] = -fx / p[_MS] + p[_GX]


# Dormand–Prince 5(4)
_C2, _C3, _C4, _C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
_A21 = 1 / 5
_A31, _A32 = 3 / 40, 9 / 40
_A41, _A42, _A43 = 44 / 45, -56 / 15, 32 / 9
_A51, _A52, _A53, _A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
_A61, _A62, _A63, _A64, _A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
_B1, _B3, _B4, _B5, _B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
_E1, _E3, _E4, _E5, _E6, _E7 = (71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40)


@njit(cache=True)
def _step(t, y, h, p, vm, k, ynew):
    """One DP5 step; returns the scaled error estimate's components in k[7]."""
    tmp = np.empty(4)
    _rhs(t, y, p, vm, k[0])
    for i in range(4):
        tmp[i] = y[i] + h * _A21 * k[0, i]
    _rhs(t + _C2 * h, tmp, p, vm, k[1])
    for i in range(4):
        tmp[i] = y[i] + h * (_A31 * k[0, i] + _A32 * k[1, i])
    _rhs(t + _C3 * h, tmp, p, vm, k[2])
    for i in range(4):
        tmp[i] = y[i] + h * (_A41 * k[0, i] + _A42 * k[1, i] + _A43 * k[2, i])
    _rhs(t + _C4 * h, tmp, p, vm, k[3])
    for i in range(4):
        tmp[i] = y[i] + h * (_A51 * k[0, i] + _A52 * k[1, i] + _A53 * k[2, i] + _A54 * k[3, i])
    _rhs(t + _C5 * h, tmp, p, vm, k[4])
    for i in range(4):
        tmp[i] = y[i] + h * (_A61 * k[0, i] + _A62 * k[1, i] + _A63 * k[2, i] + _A64 * k[3, i] + _A65 * k[4, i])
    _rhs(t + h, tmp, p, vm, k[5])
    for i in range(4):
        ynew[i] = y[i] + h * (_B1 * k[0, i] + _B3 * k[2, i] + _B4 * k[3, i] + _B5 * k[4, i] + _B6 * k[5, i])
    _rhs(t + h, ynew, p, vm, k[6])
    for i in range(4):
        k[7, i] = h * (_E1 * k[0, i] + _E3 * k[2, i] + _E4 * k[3, i] + _E5 * k[4, i] + _E6 * k[5, i] + _E7 * k[6, i])


@njit(cache=True)
def _locate(t, y, h, p, vm, k, ynew):
    """Shorten a step that crossed δ = 0 to end at the crossing: the length h' ∈ (0, h] whose end
    is on the far side of the crossing within |δ| ≤ 1e-9 c. Regula falsi (Illinois) on δ(h'). Returns h'."""
    tol = 1e-9 * p[_C]
    lo, hi = 0.0, h
    flo = _contact(t, y, p, vm)[2]
    fhi = _contact(t + h, ynew, p, vm)[2]
    side = 0
    best = h
    for _ in range(60):
        hm = hi - fhi * (hi - lo) / (fhi - flo) if fhi != flo else 0.5 * (lo + hi)
        if not (lo < hm < hi):
            hm = 0.5 * (lo + hi)
        _step(t, y, hm, p, vm, k, ynew)
        fm = _contact(t + hm, ynew, p, vm)[2]
        if (fm > 0.0) == (flo > 0.0):
            lo, flo = hm, fm
            if side == -1:
                fhi *= 0.5
            side = -1
        else:
            hi, fhi = hm, fm
            best = hm
            if side == 1:
                flo *= 0.5
            side = 1
            if abs(fm) <= tol:
                break
        if hi - lo <= 1e-15 * max(1.0, t):
            break
    _step(t, y, best, p, vm, k, ynew)
    return best


@njit(cache=True)
def _vertex(ta, fa, tb, fb, tc, fc):
    """The maximum of the parabola through three samples (the peak force between steps)."""
    d1 = (fb - fa) / (tb - ta)
    d2 = (fc - fb) / (tc - tb)
    curv = (d2 - d1) / (tc - ta)
    if curv >= 0.0:
        return fb
    tv = 0.5 * (ta + tb) - d1 / (2.0 * curv)
    return fb + d1 * (tv - tb) + curv * (tv - ta) * (tv - tb)


@njit(cache=True)
def _integrate(p, y0, t0, vm0, t_end, dt_out, rtol, atol, h_max, h0, out, imp):
    """Integrate from (t0, y0) with approach velocity vm0 (0: free flight) to t_end.

    ``out`` (n_out, 9): rows t, φ, x_s, φ̇, ẋ_s, e_x, e_y, δ, F_n at t0 + (i+1) dt_out (if n_out >
    0). ``imp`` (n_imp, 5): per impact t_start, v⁻, t_end, separation speed, peak F_n (the largest
    step-end force, refined by a parabola through the three samples around it).
    Returns (y, vm, h, n_out_written, n_impacts, n_steps, n_rejected); an impact still on at
    t_end is the last row, with NaN end time and separation speed; one on at t0 is the first,
    from t0 with the carried v⁻."""
    y = y0.copy()
    ynew = np.empty(4)
    k = np.empty((8, 4))
    t, vm, h = t0, vm0, h0
    n_out, n_imp = out.shape[0], imp.shape[0]
    iout, nimp, nsteps, nrej = 0, 0, 0, 0
    peak = 0.0
    t2, f2, t1, f1 = t, 0.0, t, 0.0                      # the last two force samples of a contact
    delta = _contact(t, y, p, vm)[2]
    in_contact = delta > 0.0
    if in_contact and vm <= 0.0:
        vm = max(_contact(t, y, p, 0.0)[3], 0.0)
    if in_contact and n_imp > 0:                         # a contact on at the start: its row from t0
        imp[0, 0] = t
        imp[0, 1] = vm
    next_out = t0 + dt_out if n_out > 0 else np.inf
    while t < t_end * (1 - 1e-15) - 1e-18:
        target = min(t_end, next_out)
        hh = min(h, h_max, target - t)
        last = hh >= target - t
        _step(t, y, hh, p, vm, k, ynew)
        err = 0.0
        for i in range(4):
            sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
            err += (k[7, i] / sc) ** 2
        err = math.sqrt(err / 4)
        if err > 1.0:
            h = hh * max(0.2, 0.9 * err ** -0.2)
            nrej += 1
            continue
        nsteps += 1
        dnew = _contact(t + hh, ynew, p, vm)[2]
        if (dnew > 0.0) != in_contact:
            hh = _locate(t, y, hh, p, vm, k, ynew)
            last = False
            t = t + hh
            for i in range(4):
                y[i] = ynew[i]
            c = _contact(t, y, p, vm)
            if not in_contact:                           # a contact starts: its approach velocity
                in_contact = True
                vm = max(c[3], 0.0)
                peak = 0.0
                t2, f2, t1, f1 = t, 0.0, t, 0.0
                if nimp < n_imp:
                    imp[nimp, 0] = t
                    imp[nimp, 1] = vm
            else:                                        # the contact ends
                in_contact = False
                if nimp < n_imp:
                    imp[nimp, 2] = t
                    imp[nimp, 3] = -c[3]
                    imp[nimp, 4] = peak
                nimp += 1
                vm = 0.0
        else:
            t = t + hh if not last else target
            for i in range(4):
                y[i] = ynew[i]
            if in_contact:
                fn = _contact(t, y, p, vm)[4]
                if fn > peak:
                    peak = fn
                if f1 > f2 and f1 >= fn and t - t1 > 0.0 and t1 - t2 > 0.0:   # a maximum at the last point
                    peak = max(peak, _vertex(t2, f2, t1, f1, t, fn))
                t2, f2, t1, f1 = t1, f1, t, fn
        fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** -0.2))
        h = max(hh * fac, h) if last else hh * fac
        if iout < n_out and t >= next_out * (1 - 1e-14):
            c = _contact(t, y, p, vm)
            out[iout, 0] = t
            for i in range(4):
                out[iout, 1 + i] = y[i]
            out[iout, 5], out[iout, 6], out[iout, 7], out[iout, 8] = c[0], c[1], c[2], c[4]
            iout += 1
            next_out = t0 + (iout + 1) * dt_out if iout < n_out else np.inf
    if in_contact and nimp < n_imp:                      # an impact still on at the end: open
        imp[nimp, 2] = np.nan
        imp[nimp, 3] = np.nan
        imp[nimp, 4] = peak
        nimp += 1
    return y, vm, h, iout, nimp, nsteps, nrej


@dataclass(frozen=True)
class Mechanism:
    """The rigid slider-crank with the rod–slider clearance (SI units)."""
    crank: float
    rod: float
    rod_mass: float
    rod_inertia: float          # about the rod's centre of mass
    rod_centroid: float         # distance of the centre of mass from the crank pin
    slider_mass: float
    gravity: tuple[float, float]
    omega: float
    law: ContactLaw
    theta0: float = 0.0

    @classmethod
    def from_model(cls, model=None, **changes) -> "Mechanism":
        """From ``models/clearance_slider_crank.yaml`` (or a model of the same layout);
        ``changes``: ``omega``, ``radial``, ``stiffness``, ``restitution``, ``friction``, ``law``
        override the model's values."""
        from ...models.loader import load_model
        m = load_model("clearance_slider_crank") if model is None else model
        crank, rod = m.member("crank"), m.member("rod")
        joint = m.clearance_joints()[0]
        law = ContactLaw.from_clearance(joint.clearance)
        law_changes = {k: changes.pop(k) for k in list(changes) if k in ContactLaw.__dataclass_fields__}
        if law_changes:
            law = replace(law, **law_changes)
        mech = cls(crank=crank.length, rod=rod.length, rod_mass=rod.mass, rod_inertia=rod.inertia,
                   rod_centroid=rod.centroid, slider_mass=m.hinge_mass(joint), gravity=m.gravity_plane(),
                   omega=m.trajectory.omega, law=law)
        return replace(mech, **changes) if changes else mech

    @property
    def period(self) -> float:
        return 2 * math.pi / self.omega

    def params(self) -> np.ndarray:
        lw = self.law
        return np.array([self.crank, self.rod, self.rod_centroid, self.rod_mass,
                         self.rod_inertia + self.rod_mass * self.rod_centroid ** 2, self.slider_mass,
                         self.gravity[0], self.gravity[1], self.omega, self.theta0, lw.radial, lw.stiffness,
                         lw.exponent, lw.hysteresis, lw.friction, lw.friction_velocity, lw.journal_radius], float)

    def ideal(self, t):
        """The ideal mechanism (no clearance) at times t: φ, x_s, φ̇, ẋ_s."""
        t = np.asarray(t, float)
        a, L, w = self.crank, self.rod, self.omega
        th = self.theta0 + w * t
        phi = np.arcsin(-a * np.sin(th) / L)
        dphi = -a * w * np.cos(th) / (L * np.cos(phi))
        xs = a * np.cos(th) + L * np.cos(phi)
        dxs = -a * w * np.sin(th) - L * np.sin(phi) * dphi
        return np.stack([phi, xs, dphi, dxs], axis=-1)

    def energy(self, t, y):
        """Kinetic + gravitational energy of the rod and the slider (the crank's is prescribed)."""
        y = np.atleast_2d(y)
        t = np.broadcast_to(np.asarray(t, float), y.shape[:1])
        a, w, d = self.crank, self.omega, self.rod_centroid
        th = self.theta0 + w * t
        phi, xs, dphi, dxs = y.T
        gx = -a * w * np.sin(th) - d * np.sin(phi) * dphi
        gy = a * w * np.cos(th) + d * np.cos(phi) * dphi
        px = a * np.cos(th) + d * np.cos(phi)
        py = a * np.sin(th) + d * np.sin(phi)
        g = self.gravity
        return (0.5 * self.rod_mass * (gx ** 2 + gy ** 2) + 0.5 * self.rod_inertia * dphi ** 2
                + 0.5 * self.slider_mass * dxs ** 2 - self.rod_mass * (g[0] * px + g[1] * py)
                - self.slider_mass * g[0] * xs)

    def contact(self, t, y, vminus=0.0):
        """(e_x, e_y, δ, δ̇, F_n, f_x, f_y, τ) at one state (the compiled law, for checks)."""
        return _contact(float(t), np.asarray(y, float), self.params(), float(vminus))


@dataclass(frozen=True)
class ReferenceRun:
    """A run of the reference: samples every ``dt`` and the impacts."""
    t: np.ndarray           # (n,)
    state: np.ndarray       # (n, 4): φ, x_s, φ̇, ẋ_s
    e: np.ndarray           # (n, 2): journal centre relative to the bearing
    delta: np.ndarray       # (n,) penetration (negative: free flight)
    fn: np.ndarray          # (n,) normal contact force
    impacts: np.ndarray     # (m, 5): t_start, v⁻, t_end, separation speed, peak F_n
    n_steps: int
    n_rejected: int
    final_state: np.ndarray
    final_vminus: float

    @property
    def restitution(self) -> np.ndarray:
        """Separation / approach speed of every completed impact."""
        i = self.impacts
        ok = np.isfinite(i[:, 2]) & (i[:, 1] > 0)
        return i[ok, 3] / i[ok, 1]


class Reference:
    """Integrates a :class:`Mechanism`: ``run`` for records, ``dynamical_system`` for Benettin."""

    def __init__(self, mech: Mechanism, *, rtol: float = 1e-9, atol_length: float = 1e-12,
                 h_max: float | None = None, max_impacts: int = 200000):
        self.mech = mech
        self.p = mech.params()
        L, w = mech.rod, mech.omega
        # absolute tolerances: a length of atol_length at the journal, its rate at the crank speed
        self.atol = np.array([atol_length / L, atol_length, atol_length * w / L, atol_length * w])
        self.rtol = float(rtol)
        self.h_max = mech.period / 2000 if h_max is None else float(h_max)
        self.max_impacts = int(max_impacts)

    def initial_state(self) -> np.ndarray:
        """The ideal mechanism's state at t = 0: the journal centred in the bearing."""
        return self.mech.ideal(0.0)

    def run(self, t_end: float, dt: float, *, y0=None, t0: float = 0.0, vminus0: float = 0.0) -> ReferenceRun:
        y0 = self.initial_state() if y0 is None else np.asarray(y0, float)
        n = int(round((t_end - t0) / dt))
        out = np.zeros((n, 9))
        imp = np.zeros((self.max_impacts, 5))
        y, vm, _, nout, nimp, nst, nrej = _integrate(self.p, y0, float(t0), float(vminus0), t0 + n * dt, float(dt),
                                                     self.rtol, self.atol, self.h_max, self.h_max / 10, out, imp)
        out = out[:nout]
        nimp_rec = min(nimp, self.max_impacts)
        return ReferenceRun(t=out[:, 0], state=out[:, 1:5], e=out[:, 5:7], delta=out[:, 7], fn=out[:, 8],
                            impacts=imp[:nimp_rec], n_steps=int(nst), n_rejected=int(nrej),
                            final_state=y, final_vminus=float(vm))

    def dynamical_system(self) -> "ReferenceSystem":
        return ReferenceSystem(self)


class ReferenceSystem:
    """The reference as an :class:`~flexchaos.analysis.benettin.DynamicalSystem`.

    State ``(t, φ, x_s, φ̇, ẋ_s, v⁻)``: the time (the system is forced) and the impact's approach
    velocity (the hybrid memory of the contact law) ride along; perturbations are confined to the
    four mechanical coordinates (``perturbation_basis``) and measured in metres at the journal
    (``state_weights``: L for φ, 1 for x_s, L/ω and 1/ω for the rates)."""

    def __init__(self, ref: Reference, y0=None, t0: float = 0.0):
        self.ref = ref
        self.t = float(t0)
        self.y = ref.initial_state() if y0 is None else np.asarray(y0, float).copy()
        self.vm = 0.0
        self.h = ref.h_max / 10
        self.n_steps = 0

    @property
    def time(self) -> float:
        return self.t

    def get_state(self) -> np.ndarray:
        return np.r_[self.t, self.y, self.vm]

    def set_state(self, s) -> None:
        s = np.asarray(s, float)
        self.t, self.y, self.vm = float(s[0]), s[1:5].copy(), float(s[5])
        c = _contact(self.t, self.y, self.ref.p, self.vm)
        if c[2] <= 0.0:
            self.vm = 0.0
        elif self.vm <= 0.0:                 # a perturbed state inside the wall the reference was not
            self.vm = max(c[3], 0.0)

    def advance(self, duration: float) -> None:
        y, vm, h, _, _, nst, _ = _integrate(self.ref.p, self.y, self.t, self.vm, self.t + float(duration), 1.0,
                                            self.ref.rtol, self.ref.atol, self.ref.h_max, self.h,
                                            np.zeros((0, 9)), np.zeros((0, 5)))
        self.t += float(duration)
        self.y, self.vm, self.h = y, vm, max(h, 1e-12)
        self.n_steps += nst

    def approach_velocities(self) -> np.ndarray:
        """(1,): the impact memory v⁻ now [m/s] (0 in free flight), as the backends' systems."""
        return np.array([self.vm])

    def state_weights(self) -> np.ndarray:
        L, w = self.ref.mech.rod, self.ref.mech.omega
        return np.array([0.0, L, 1.0, L / w, 1.0 / w, 0.0])

    def perturbation_basis(self) -> np.ndarray:
        b = np.zeros((6, 4))
        b[1:5] = np.eye(4)
        return b


__all__ = ["Mechanism", "Reference", "ReferenceRun", "ReferenceSystem"]
