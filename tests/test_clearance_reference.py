"""The independent reference for the slider-crank with a rod–slider clearance
(validation/clearance_reference.py): its equations, its contact law and its integrator."""

import math

import numpy as np
import pytest

from flexchaos.backends.contact import ContactLaw
from flexchaos.validation.bench.clearance_reference import Mechanism, Reference


@pytest.fixture(scope="module")
def mech():
    return Mechanism.from_model()


def test_from_model_reads_the_published_data_set(mech):
    assert (mech.crank, mech.rod, mech.rod_mass, mech.slider_mass) == (0.05, 0.12, 0.21, 0.14)
    assert mech.omega == pytest.approx(5000 * 2 * math.pi / 60)
    assert mech.law.radial == 5e-4 and mech.law.restitution == 0.9
    m2 = Mechanism.from_model(radial=1e-4, omega=100.0)
    assert m2.law.radial == 1e-4 and m2.omega == 100.0 and m2.law.stiffness == mech.law.stiffness


def test_compiled_law_is_backends_contact_law():
    """The compiled force equals ContactLaw.pin at states in and out of contact (friction on)."""
    law = ContactLaw(radial=5e-4, stiffness=6.95e10, restitution=0.8, friction=0.2, journal_radius=0.01,
                     friction_velocity=1e-3)
    mech = Mechanism.from_model(law=law.law, restitution=0.8, friction=0.2, friction_velocity=1e-3)
    rng = np.random.default_rng(3)
    ideal = mech.ideal(0.0013)
    n_contact = 0
    for _ in range(40):
        y = ideal + np.r_[rng.normal(0, 5e-3), rng.normal(0, 5e-4), rng.normal(0, 20.0), rng.normal(0, 2.0)]
        vm = abs(rng.normal(0, 1.0))
        ex, ey, delta, rate, fn, fx, fy, tau = mech.contact(0.0013, y, vm)
        th = mech.omega * 0.0013
        a, L = mech.crank, mech.rod
        vj = np.array([-a * mech.omega * math.sin(th) - L * math.sin(y[0]) * y[2],
                       a * mech.omega * math.cos(th) + L * math.cos(y[0]) * y[2]])
        pc = law.pin([ex, ey], vj - [y[3], 0.0], vm, omega_journal=y[2], omega_bearing=0.0)
        assert delta == pytest.approx(pc.delta, abs=1e-15)
        assert [fx, fy] == pytest.approx(pc.force, rel=1e-10, abs=1e-9)
        assert tau == pytest.approx(pc.torque[0], rel=1e-10, abs=1e-12)
        n_contact += pc.in_contact
    assert 5 < n_contact < 35


def _power_balance(mech, t, y, vm):
    """dE/dt from the equations of motion against the crank's power minus the contact's."""
    from flexchaos.validation.bench.clearance_reference import _rhs
    p = mech.params()
    dy = np.empty(4)
    _rhs(t, y, p, vm, dy)
    eps = 1e-9
    dE = (mech.energy(t + eps, y + eps * dy)[0] - mech.energy(t - eps, y - eps * dy)[0]) / (2 * eps)
    a, w, d, th = mech.crank, mech.omega, mech.rod_centroid, mech.omega * t
    ex, ey, delta, rate, fn, fx, fy, tau = mech.contact(t, y, vm)
    phi, _, dphi, _ = y
    # the crank's force on the rod: R = m_r G'' - m_r g - f; power R . A'
    ddphi = dy[2]
    gdd = np.array([-a * w * w * math.cos(th) - d * (math.cos(phi) * dphi ** 2 + math.sin(phi) * ddphi),
                    -a * w * w * math.sin(th) - d * (math.sin(phi) * dphi ** 2 - math.cos(phi) * ddphi)])
    R = mech.rod_mass * (gdd - np.asarray(mech.gravity)) - np.array([fx, fy])
    crank_power = R @ np.array([-a * w * math.sin(th), a * w * math.cos(th)])
    contact_power = -fn * rate                          # frictionless: f . e' = -F_n delta'
    return dE, crank_power + contact_power, abs(crank_power) + abs(contact_power)


def test_power_balance_of_the_equations(mech):
    """d(T + V)/dt equals the crank's power plus the contact force's power on the relative motion,
    at states in free flight and in contact: the Lagrange equations are the mechanism's."""
    rng = np.random.default_rng(0)
    for k in range(30):
        t = rng.uniform(0, mech.period)
        y = mech.ideal(t) + np.r_[rng.normal(0, 3e-3), rng.normal(0, 3e-4), rng.normal(0, 5.0), rng.normal(0, 0.5)]
        dE, power, scale = _power_balance(mech, t, y, 0.5)
        assert dE == pytest.approx(power, abs=1e-6 * scale + 1e-9)


def test_energy_balance_in_free_flight():
    """A clearance too large to be touched (1 m), the crank at 20 rad/s, gravity on: the rod swings
    as a pendulum driven at its pin and the slider coasts. T + V changes by the crank's work
    (its power integrated by Simpson's rule over the samples) to 1e-8 of that work's scale."""
    from scipy.integrate import simpson
    mech = Mechanism.from_model(omega=20.0, radial=1.0)
    ref = Reference(mech)
    y0 = mech.ideal(0.0) + np.r_[0.0, 0.0, 0.0, 0.3]
    run = ref.run(0.5, 1e-4, y0=y0)
    assert len(run.impacts) == 0
    t = np.r_[0.0, run.t]
    y = np.vstack([y0, run.state])
    power = np.array([_power_balance(mech, ti, yi, 0.0)[1] for ti, yi in zip(t, y)])
    work = np.array([simpson(power[:i + 1], x=t[:i + 1]) for i in range(2, t.size, 500)])
    dE = mech.energy(t[2::500], y[2::500]) - mech.energy(0.0, y0)[0]
    scale = simpson(np.abs(power), x=t)
    assert scale > 0.01                                   # the crank does work: not a trivial motion
    assert np.abs(dE - work).max() < 1e-8 * scale


@pytest.mark.parametrize("law, cr, realised", [("lankarani_nikravesh", 0.9, 0.9131), ("flores", 0.7, 0.6830)])
def test_restitution_per_impact(law, cr, realised):
    """Crank at rest, no gravity: the slider hits the journal at 0.5 m/s and they rattle. Every
    impact's separation / approach speed is the law's realised restitution (docs/clearance.md),
    whatever the speed of that impact."""
    mech = Mechanism.from_model(omega=1e-3, gravity=(0.0, 0.0), law=law, restitution=cr)
    ref = Reference(mech, h_max=1e-5)
    y0 = mech.ideal(0.0) + np.r_[0.0, 0.0, 0.0, 0.5]
    run = ref.run(0.02, 1e-4, y0=y0)
    e = run.restitution
    assert len(e) >= 3
    assert run.impacts[0, 1] == pytest.approx(0.5, rel=1e-6)
    # the rod's rotation makes the impacts oblique at the journal: the separation rate is along the
    # normal; impacts of a point mass on a pendulum tip along the normal keep the law's ratio
    assert e == pytest.approx(realised, abs=2e-3)


def test_tight_clearance_gives_the_ideal_mechanism():
    """c = 1 µm with a stiff contact (1e13 N/m^1.5): the slider follows the ideal slider-crank to
    within the clearance plus the contact's penetration (a few µm on a 0.1 m stroke)."""
    mech = Mechanism.from_model(radial=1e-6, stiffness=1e13)
    ref = Reference(mech)
    run = ref.run(2 * mech.period, mech.period / 200)
    ideal = mech.ideal(run.t)
    pen = (mech.law.radial + max(run.delta.max(), 0.0))
    assert np.abs(run.state[:, 1] - ideal[:, 1]).max() < 1.5 * pen
    assert np.abs(run.state[:, 0] - ideal[:, 0]).max() * mech.rod < 1.5 * pen
    assert run.delta.max() < 5e-6
    # the ideal stroke is 2 a = 0.1 m: the error is 1e-5 of it
    assert np.ptp(run.state[:, 1]) == pytest.approx(2 * mech.crank, rel=1e-4)


def test_located_contact_starts_and_step_independence(mech):
    """Every contact start is located (|δ| <= 1e-9 c there) so v⁻ does not depend on the steps:
    the first impacts of the base case at two tolerances agree to 1e-6 (times, v⁻) and 5e-5 (peaks)."""
    a = Reference(mech, rtol=1e-9).run(mech.period, mech.period / 100)
    b = Reference(mech, rtol=1e-11, h_max=mech.period / 8000).run(mech.period, mech.period / 100)
    n = 4
    assert a.impacts[:n, 0] == pytest.approx(b.impacts[:n, 0], rel=1e-6)
    assert a.impacts[:n, 1] == pytest.approx(b.impacts[:n, 1], rel=1e-6)
    assert a.impacts[:n, 4] == pytest.approx(b.impacts[:n, 4], rel=5e-5)     # peaks between steps: parabola
