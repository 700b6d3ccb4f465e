"""The paper's KED finite-element backend."""

import json

import numpy as np
import pytest

from flexchaos.backends import create
from flexchaos.backends.fe import kernels
from flexchaos.backends.fe.element import element_matrices
from flexchaos.errors import DivergenceError, SimulationError

BETA_L = np.array([1.875104, 4.694091, 7.854757])


def euler_bernoulli(model):
    b = model.members[0]
    EI, rhoA = model.bending_stiffness(b), model.mass_per_length(b)
    return BETA_L**2 / (2 * np.pi * b.length**2) * np.sqrt(EI / rhoA)


def bending_frequencies(sim, n=3):
    """Bending frequencies (axial modes, if any in range, dropped by their shape)."""
    ds = sim.modes(n=8)
    f, shapes = ds.frequency_hz.values, ds["shape"].values
    labels = sim.mesh.dof_labels
    axial_dofs = [i for i, lab in enumerate(labels) if lab.endswith(":x")]
    out = []
    for k in range(f.size):
        s = shapes[:, k] / np.abs(shapes[:, k]).max()
        if np.abs(s[axial_dofs]).max() < 0.5:
            out.append(f[k])
    return np.array(out[:n])


def test_element_symmetry_and_rigid_modes():
    m, k = element_matrices(0.3, 6.0, 1e8, 5e3)
    assert np.allclose(m, m.T) and np.allclose(k, k.T)
    L = 0.3
    translation_u = np.array([1, 0, 0, 0, 1, 0, 0, 0.0])
    translation_w = np.array([0, 1, 0, 0, 0, 1, 0, 0.0])
    rotation = np.array([0, 0, 1, 0, 0, L, 1, 0.0])
    for r in (translation_u, translation_w, rotation):
        assert np.abs(k @ r).max() < 1e-6 * np.abs(k).max()
    assert r @ m @ r > 0
    # total mass from the consistent mass matrix
    assert translation_u @ m @ translation_u == pytest.approx(6.0 * 0.3)


def test_cantilever_four_elements_within_001_percent(cantilever):
    sim = create("fe", cantilever)
    f = bending_frequencies(sim)
    err = np.abs(f / euler_bernoulli(cantilever) - 1)
    assert err.max() < 1e-4, err


def test_cantilever_two_elements_f1_f2_to_1e5(cantilever):
    """The element with the natural (variational) tip condition gives f1, f2 to 1e-5 with two
    elements. The default imposes w'' = 0 at the free end (moment-free ends), which removes one
    coordinate the coarse mesh uses: f2 is then 1.07e-5 off (8.5e-8 for f1)."""
    two = cantilever.with_updates(members=[{**cantilever.members[0].model_dump(), "elements": 2}])
    eb = euler_bernoulli(cantilever)[:2]
    f = bending_frequencies(create("fe", two, moment_free_ends=False), 2)
    assert np.abs(f / eb - 1).max() < 1e-5
    f = bending_frequencies(create("fe", two), 2)
    assert np.abs(f / eb - 1).max() < 1.2e-5


def test_robot_f1_at_test_pose(fe_robot):
    f1 = float(fe_robot.modes(n=1).frequency_hz[0])
    assert f1 == pytest.approx(6.84, rel=0.005)


def test_robot_dof_counts(robot):
    assert create("fe", robot).n_dof == 43
    assert create("fe", robot, share_collinear_curvature=True).n_dof == 42     # the paper's count
    assert create("fe", robot, refine=2).n_dof > 43


def test_refinement_converges(robot):
    f1 = [float(create("fe", robot, refine=r).modes(n=1).frequency_hz[0]) for r in (1, 2)]
    assert abs(f1[1] / f1[0] - 1) < 1e-3


def test_modes_change_with_pose(fe_robot):
    f_test = float(fe_robot.modes(n=1).frequency_hz[0])
    f_other = float(fe_robot.modes([0.0, 1.3, -0.5, 0.0, 0.0], n=1).frequency_hz[0])
    assert abs(f_other - f_test) > 0.01


def test_rayleigh_damping_ratio_at_anchors(fe_robot, robot):
    ds = fe_robot.modes(n=1)
    assert float(ds.damping_ratio[0]) == pytest.approx(robot.damping.ratio, rel=1e-3)


def test_newmark_and_rk4_agree_on_a_short_run(fe_robot):
    a = fe_robot.simulate(t_end=0.05, dt=1e-4, method="newmark")
    b = fe_robot.simulate(t_end=0.05, dt=1e-3, method="rk4")
    sa = a.sel(time=b.time, method="nearest")
    for v in ("x", "y", "rz"):
        scale = float(np.abs(sa[v]).max())
        assert float(np.abs(sa[v].values - b[v].values).max()) < 2e-3 * scale, v
    assert json.loads(b.attrs["settings"])["rk4_substeps"] > 1


def test_rk4_refuses_too_many_substeps(robot):
    sim = create("fe", robot, rk4_max_substeps=1000)
    with pytest.raises(SimulationError, match=r"rk4 needs a step of at most"):
        sim.simulate(t_end=1.0, method="rk4")


def free_vibration(cantilever, method, dt, n_steps, first_mode=False):
    """Undamped free vibration of the cantilever from a deflected state, motor locked."""
    model = cantilever.with_updates(trajectory={"type": "motor", "motor": "clamp", "kind": "constant_speed",
                                                "omega": 0.0, "t_end": n_steps * dt})
    sim = create("fe", model)
    s = sim.run_settings(dt=dt, method=method)
    motion, phi, phid, acc = sim.prepare(s)
    M, K, F = sim.matrices()
    U0 = np.linalg.solve(K, _tip_load(sim))
    if first_mode:
        import scipy.linalg as sla
        U0 = sla.eigh(K, M)[1][:, 0] * 1e-3
    U, V, A, _ = sim.integrate(s, phi, phid, acc, U0=U0, V0=np.zeros(sim.n_dof))
    E = 0.5 * np.einsum("ki,ij,kj->k", V, M, V) + 0.5 * np.einsum("ki,ij,kj->k", U, K, U)
    return E


def _tip_load(sim):
    f = np.zeros(sim.n_dof)
    f[sim.tool_dofs[1]] = 100.0
    return f


def test_newmark_conserves_energy_undamped(cantilever):
    E = free_vibration(cantilever, "newmark", 1e-3, 400)
    assert np.abs(E / E[0] - 1).max() < 1e-10


def test_rk4_energy_drift_is_small(cantilever):
    """RK4 is dissipative at (ωh)^6: negligible for the first mode at the substep it chooses,
    visible for a static-load start whose high modes sit near the stability limit."""
    E = free_vibration(cantilever, "rk4", 1e-4, 200, first_mode=True)
    assert np.abs(E / E[0] - 1).max() < 1e-10
    E = free_vibration(cantilever, "rk4", 1e-4, 200)
    assert 0 < E[0] - E[-1] < 1e-3 * E[0]          # loses energy, never gains it
    assert np.all(np.diff(E) <= 1e-12 * E[0])


def test_response_has_expected_shape(fe_robot):
    ds = fe_robot.simulate(t_end=2.0)
    assert ds.sizes["time"] == 201
    assert float(ds.time[-1]) == pytest.approx(2.0)
    # the wrist sags under gravity (y < 0 on average) and the elastic motion is small
    assert float(ds.y.mean()) < 0
    assert float(np.abs(ds.x).max()) < 0.01


def test_divergence_is_detected(robot):
    sim = create("fe", robot, divergence_bound=1e-6)
    with pytest.raises(DivergenceError, match=r"blew up at t = "):
        sim.simulate(t_end=1.0)


def test_static_initial_state_removes_start_transient(robot):
    static = robot.with_updates(solver={"initial_state": "static"})
    ds_s = create("fe", static).simulate(t_end=1.0)
    ds_r = create("fe", robot).simulate(t_end=1.0)
    rough_s = float(np.abs(np.diff(ds_s.y.values, 2)).max())
    rough_r = float(np.abs(np.diff(ds_r.y.values, 2)).max())
    assert rough_s < 0.1 * rough_r


def test_node_kinematics_equals_the_point_kinematics(fe_robot):
    """The compiled per-node rigid kinematics against LinkageMotion's own point and angle
    kinematics, node by node (bit-identical here; round-off is allowed on other compilers)."""
    from flexchaos.backends.fe.mesh import node_kinematics
    for radius in (0.05, 0.08):
        lm = fe_robot.plan(fe_robot.run_settings(t_end=20.0, radius=radius)).linkage
        phi, phid, acc = node_kinematics(fe_robot.mesh, fe_robot.linkage, lm)
        mesh, lk = fe_robot.mesh, fe_robot.linkage
        for e, member in enumerate(mesh.elem_member):
            angle, rate, _ = lm.member_angle(member)
            np.testing.assert_allclose(phi[:, e], angle, rtol=0, atol=1e-14)
            np.testing.assert_allclose(phid[:, e], rate, rtol=0, atol=1e-14)
        for i, (member, s) in enumerate(zip(mesh.node_members, mesh.node_station)):
            _, _, a = lm.point_local(lk.body_of[member], lk.layout[member].local(s))
            np.testing.assert_allclose(acc[:, i, :2], a, rtol=0, atol=1e-13 * max(1.0, np.abs(a).max()))
            np.testing.assert_allclose(acc[:, i, 2], lm.member_angle(member)[2], rtol=0, atol=1e-14)
            assert not acc[:, i, 3].any()


def test_integrating_the_tool_columns_only_gives_the_same_numbers(fe_robot):
    """simulate() keeps only the tool's coordinates (Newmark blocks through a small buffer):
    the same arithmetic as the full integration, bit for bit on one machine."""
    s = fe_robot.run_settings(t_end=45.37)           # more than two blocks, a partial last one
    _, phi, phid, acc = fe_robot.prepare(s)
    full = fe_robot.integrate(s, phi, phid, acc)[:3]
    cols = list(fe_robot.tool_dofs) + [-1]
    kept = fe_robot.integrate(s, phi, phid, acc, columns=cols)[:3]
    for X, x in zip(full, kept):
        assert x.shape == (s.n_steps + 1, len(cols))
        np.testing.assert_array_equal(x[:, :3], X[:, fe_robot.tool_dofs])
        assert not x[:, 3].any()


def test_cholesky_kernel():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(7, 7))
    spd = a @ a.T + 7 * np.eye(7)
    L = spd.copy()
    assert kernels.cholesky(L)
    b = rng.normal(size=7)
    x = np.empty(7)
    kernels.cho_solve(L, b, x)
    assert np.allclose(spd @ x, b)
    assert not kernels.cholesky(-np.eye(3))


@pytest.fixture(scope="module")
def frozen_decay_rate(fe_robot):
    """−ζ1·ω1 of the frozen structure, averaged over poses along the trajectory."""
    from flexchaos.validation.report.tasks import modal_decay_rate
    return modal_decay_rate(fe_robot)


def test_model_based_lle_is_the_least_damped_mode(fe_robot, frozen_decay_rate):
    """Eq. (23) is linear in U: nearby trajectories converge at the slowest modal decay rate."""
    from flexchaos.analysis import benettin_lle
    res = benettin_lle(fe_robot.dynamical_system(t_end=36.0, dt=1e-3), renorm_interval=0.5,
                       t_total=30.0, t_transient=5.0, t_align=15.0)
    assert res.exponent == pytest.approx(frozen_decay_rate, rel=0.02)


def test_model_based_lle_at_paper_step_is_numerical(fe_robot):
    """At dt = 0.01 s average-acceleration Newmark (A- but not L-stable) lets the stiff,
    heavily damped axial modes ring at Nyquist almost undamped: the twin-trajectory exponent
    is then set by the integrator (≈ −4/(h²|λ|)), not by the structure."""
    from flexchaos.analysis import benettin_lle
    res = benettin_lle(fe_robot.dynamical_system(t_end=36.0, dt=0.01), renorm_interval=0.5,
                       t_total=30.0, t_transient=5.0, t_align=15.0)
    assert -0.1 < res.exponent < 0


def test_dynamical_system_state_carries_time(fe_robot):
    s = fe_robot.dynamical_system(t_end=1.0)
    x0 = s.get_state()
    s.advance(0.5)
    x1 = s.get_state()
    assert x1[-1] == pytest.approx(0.5)
    s.set_state(x0)
    assert s.time == 0.0
    s.advance(0.5)
    assert np.array_equal(s.get_state(), x1)          # deterministic replay
    with pytest.raises(SimulationError):
        s.advance(1.0)
