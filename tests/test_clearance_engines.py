"""Clearance joints on the exudyn and mujoco backends (issue 13, part 1): the same contact law
(backends/contact.py) between separately moving journal and bearing, against each backend's
ideal mechanism (a tight, stiff clearance) and against fe's contact statistics (the benchmark's
clearance on the flexible-rod slider-crank; a rattling pin's trajectories are not expected to
agree, so statistics are compared: the fraction of time in free flight, the mean and the peak
normal force). Measured figures: docs/clearance.md."""

from __future__ import annotations

import numpy as np
import pytest

from flexchaos import backends
from flexchaos.errors import UnsupportedFeature
from flexchaos.models import load_model
from flexchaos.models.loader import validate_model
from flexchaos.results import load, save, settings_of
from flexchaos.validation.tolerances import TOLERANCES

ENGINES = [pytest.param("exudyn", marks=pytest.mark.exudyn), pytest.param("mujoco", marks=pytest.mark.mujoco)]


def need(backend):
    why = backends.unavailable_reason(backend)
    if why is not None:
        pytest.skip(why)


def loose_slider_crank(radial, stiffness, restitution=0.9, joint=3, **extra):
    """bench_slider_crank (flexible rod, rigid crank) with a clearance in its slider pin (joint 3)
    or its crank pin (joint 1)."""
    d = load_model("bench_slider_crank").model_dump(mode="json")
    d["linkage"]["joints"][joint]["clearance"] = {"radial": radial, "stiffness": stiffness,
                                                  "restitution": restitution, **extra}
    return validate_model(d)


# ---------------------------------------------------------------- a tight, stiff clearance
@pytest.fixture(scope="module", params=[(b, j) for b in ("exudyn", "mujoco") for j in (3, 1)],
                ids=["exudyn-slider", "exudyn-crank_pin", "mujoco-slider", "mujoco-crank_pin"])
def tight(request):
    """1 µm, 1e12 N/m^1.5 over 2 ms at dt = 2e-5 s, beside the same backend's ideal mechanism."""
    backend, joint = request.param
    need(backend)
    ds = backends.create(backend, loose_slider_crank(1e-6, 1e12, joint=joint)).simulate(t_end=0.002, dt=2e-5)
    ideal = backends.create(backend, load_model("bench_slider_crank")).simulate(t_end=0.002, dt=2e-5)
    return backend, ds, ideal



def _assert_restores_bit_for_bit(system, step=5e-4):
    """A state saved now and restored after an advance continues exactly as the first time."""
    x = system.get_state()
    system.advance(step)
    ahead = system.get_state()
    system.set_state(x)
    system.advance(step)
    assert np.array_equal(system.get_state(), ahead)

@pytest.mark.parametrize("backend", ENGINES)
def test_the_backend_declares_clearance_joints(backend):
    need(backend)
    assert "clearance_joints" in backends.get(backend).features


def test_a_tight_clearance_reproduces_the_ideal_mechanism(tight):
    """The rod midpoint's deflection moves off the ideal mechanism's by the order of the clearance
    plus the penetration, as in fe (measured: exudyn 5.7e-7 m on the slider, 7.8e-7 m on the crank
    pin; mujoco 1.1e-7 m, 2.3e-7 m; on deflections of 7.9e-4 m)."""
    backend, ds, ideal = tight
    dmax = float(ds.contact_delta.max())
    assert 0 < dmax < 5e-6                                       # in contact, shallow
    diff = float(np.abs(ds.y - ideal.y).max())
    assert diff < 3 * (1e-6 + dmax) and diff < 2e-3 * float(np.abs(ideal.y).max()), (backend, diff)


@pytest.mark.mujoco
def test_mujoco_a_tight_loop_closing_clearance_pin_reproduces_the_ideal_four_bar():
    """The crank-rocker's coupler-rocker pin, where mujoco's chain closes its loop, with a 1 µm,
    1e12 N/m^1.5 clearance held in contact by gravity and inertia: the loop is closed by the
    contact alone and 0.01 s at dt = 1e-4 s follows the ideal mechanism (measured over 0.02 s:
    penetration 2.2e-9 m, rocker-tip deflection within 7e-8 m of the ideal run's 2.1e-6 m; exudyn,
    whose pins have no tree to cut, the same within 6e-8 m)."""
    need("mujoco")
    d = load_model("crank_rocker").model_dump(mode="json")
    d["linkage"]["joints"][2]["clearance"] = {"radial": 1e-6, "stiffness": 1e12, "restitution": 0.9}
    ds = backends.create("mujoco", validate_model(d)).simulate(t_end=0.01, dt=1e-4)
    ideal = backends.create("mujoco", load_model("crank_rocker")).simulate(t_end=0.01, dt=1e-4)
    dmax = float(ds.contact_delta.max())
    assert 0 < dmax < 1e-7 and float(ds.contact_fn.max()) > 0
    assert settings_of(ds)["loops_closed_at"] == [] and settings_of(ideal)["loops_closed_at"] == ["rocker_pin"]
    diff = float(np.abs(ds.y - ideal.y).max())
    assert diff < 0.1 * float(np.abs(ideal.y).max()), diff


def test_the_contact_quantities_are_fes(tight, tmp_path):
    """The same variables as fe's (names, dims, units), consistent with each other, and through a
    NetCDF file unchanged."""
    backend, ds, _ = tight
    for v, unit in (("contact_ex", "m"), ("contact_ey", "m"), ("contact_delta", "m"), ("contact_fn", "N")):
        assert ds[v].dims == ("time", "clearance_joint") and ds[v].attrs["units"] == unit
    assert list(ds.clearance_joint.values) in (["slider"], ["crank_pin"])
    e = np.hypot(ds.contact_ex, ds.contact_ey).values[:, 0]
    delta, fn = ds.contact_delta.values[:, 0], ds.contact_fn.values[:, 0]
    assert np.allclose(e - 1e-6, delta, atol=1e-15)
    assert np.all(fn[delta <= 0] == 0) and np.all(fn >= 0) and fn.max() > 100 and (fn[delta > 0] > 0).any()
    assert "contact" in settings_of(ds)
    # the impact table: fe's columns over (impact), each impact inside the run, ends after starts
    for v in ("impact_joint", "impact_time", "impact_velocity", "impact_peak_force", "impact_end",
              "impact_peak_delta", "impact_over"):
        assert ds[v].dims == ("impact",), v
    assert ds.sizes["impact"] >= 1 and (ds.impact_joint == 0).all()
    t0, t1 = ds.impact_time.values, ds.impact_end.values
    assert (0 < t0).all() and (t0 <= t1).all() and (t1 <= float(ds.time[-1]) + 1e-12).all()
    assert (ds.impact_velocity >= 0).all() and (ds.impact_peak_force > 0).all()
    # the peaks are over the internal steps, which include every sample but the run's last
    assert float(ds.impact_peak_force.max()) >= float(ds.contact_fn[:-1].max()) * (1 - 1e-9)
    back = load(save(ds, tmp_path / f"{backend}.nc"))
    assert np.array_equal(back.contact_fn.values, ds.contact_fn.values)


# ---------------------------------------------------------------- the benchmark clearance vs fe
T_STATS, DT_STATS = 0.004, 1e-5     # 4 ms: about 25 impacts, the first two near 0.5 ms


def contact_statistics(ds):
    delta, fn = ds.contact_delta.values[:, 0], ds.contact_fn.values[:, 0]
    return {"free_flight": float((delta <= 0).mean()), "peak": float(fn.max()), "mean": float(fn.mean()),
            "first_impact": (float(ds.impact_time[0]), float(ds.impact_velocity[0]))}


@pytest.fixture(scope="module")
def fe_statistics():
    ds = backends.create("fe", loose_slider_crank(5e-4, 6.95e10)).simulate(t_end=T_STATS, dt=DT_STATS)
    return contact_statistics(ds)


@pytest.mark.parametrize("backend", ENGINES)
def test_the_benchmark_clearance_gives_fes_contact_statistics(backend, fe_statistics):
    """0.5 mm, 6.95e10 N/m^1.5, c_r = 0.9 in the slider pin at 150 rad/s, 4 ms at dt = 1e-5 s:
    the time in free flight and the mean normal force agree with fe's within the tolerance
    table's bounds (set from the scatter of each backend over steps, docs/clearance.md), the
    peak force within its backend's bound (mujoco's hinge chain is axially rigid: its first
    impact is about twice as hard, and it flies a little longer)."""
    need(backend)
    ds = backends.create(backend, loose_slider_crank(5e-4, 6.95e10)).simulate(t_end=T_STATS, dt=DT_STATS)
    got, ref = contact_statistics(ds), fe_statistics
    assert TOLERANCES[f"clearance_free_flight_vs_fe.{backend}"].passed(got["free_flight"], ref["free_flight"]), (got, ref)
    assert TOLERANCES["clearance_mean_force_vs_fe"].passed(got["mean"], ref["mean"]), (got, ref)
    assert TOLERANCES[f"clearance_peak_force_vs_fe.{backend}"].passed(got["peak"], ref["peak"]), (got, ref)
    assert float(ds.contact_delta.max()) < 0.1 * 5e-4           # shallow: the contact is stiff
    # the first impact comes before the rattling parts the trajectories (fe's converges in dt,
    # docs/clearance.md): measured 0.44564 ms, 2.341 m/s (exudyn), 0.44466 ms, 2.247 m/s (mujoco)
    # against fe's 0.4456 ms, 2.385 m/s
    (t1, v1), (t0, v0) = got["first_impact"], ref["first_impact"]
    assert abs(t1 - t0) < 2e-6 and abs(v1 / v0 - 1) < 0.1, (got, ref)


# ---------------------------------------------------------------- what each backend does not build
@pytest.mark.parametrize("backend", ENGINES)
def test_the_engine_export_refuses_clearance_joints(backend, capsys):
    """The engines' own files would have the joints open (the force is flexchaos'): refused."""
    need(backend)
    from flexchaos.backends.export import export_text
    from flexchaos.errors import FlexchaosError
    with pytest.raises(FlexchaosError, match=r"clearance joints \(slider\).*nothing exported"):
        export_text(backends.create(backend, loose_slider_crank(5e-4, 6.95e10)))


@pytest.mark.parametrize("backend", ENGINES)
def test_the_dynamical_system_gives_the_journal_offset(backend):
    """``offset()`` of the system (for records too long for one response) is the response's
    contact_ex, contact_ey at the same time."""
    need(backend)
    sim = backends.create(backend, loose_slider_crank(5e-4, 6.95e10))
    ds = sim.simulate(t_end=6e-4, dt=1e-5)
    system = sim.dynamical_system(t_end=1e-3, dt=1e-5)
    system.advance(6e-4)
    e = system.offset()
    assert e.shape == (1, 2)
    ref = np.array([float(ds.contact_ex[-1, 0]), float(ds.contact_ey[-1, 0])])
    assert np.abs(e[0] - ref).max() < 1e-9, (e, ref)


@pytest.mark.exudyn
def test_exudyn_refuses_friction_naming_the_joint():
    """When the backend is created (it was at simulate(), after planning and building), as
    docs/clearance.md says."""
    need("exudyn")
    m = loose_slider_crank(5e-4, 6.95e10, joint=1, friction=0.1, journal_radius=0.005)
    with pytest.raises(UnsupportedFeature, match=r"clearance joint 'crank_pin' has friction 0.1"):
        backends.create("exudyn", m)


@pytest.mark.exudyn
def test_exudyn_system_carries_the_impact_memory():
    """The dynamical system's state holds each clearance joint's impact memory (approach velocity,
    penetration and rate at the last step's start): a run restored from it continues bit for
    bit; its velocity weight is the lowest elastic frequency's, not a free journal's zero mode."""
    need("exudyn")
    sim = backends.create("exudyn", loose_slider_crank(5e-4, 6.95e10))
    system = sim.dynamical_system(t_end=0.002, dt=1e-5)
    assert system.omega1 / (2 * np.pi) == pytest.approx(206.18, rel=1e-3)      # the open-slider rod's f1
    system.advance(5e-4)
    assert system.get_state().size == 2 * system.n + 3 + 1               # [q, q̇, (v⁻, δ, δ̇), t]
    assert system.approach_velocities().tolist() == [system.get_state()[2 * system.n]]
    assert system.state_weights()[2 * system.n:].sum() == 0 and not system.perturbation_basis()[2 * system.n:].any()
    _assert_restores_bit_for_bit(system)


# ---------------------------------------------------------------- exudyn's all-rigid benchmark
def _rigid_benchmark(config=None):
    """models/clearance_slider_crank with the slider's clearance changed (``config``) or removed
    (``None``: the ideal rigid slider-crank)."""
    d = load_model("clearance_slider_crank").model_dump(mode="json")
    slider = d["linkage"]["joints"][2]
    slider["clearance"] = None if config is None else {**slider["clearance"], **config}
    return validate_model(d)


def _period():
    return 2 * np.pi / load_model("clearance_slider_crank").trajectory.omega


@pytest.mark.exudyn
def test_exudyn_rigid_body_follows_the_ideal_rigid_slider_crank():
    """The unclamped rigid rod as an Exudyn rigid body, pinned to the crank and held on the slider
    axis (no clearance): the mechanism has no degree of freedom left, and the rod end (the slider
    position) and the rod angle follow the shared rigid kinematics (models.motion) to the
    constraints' round-off (measured over a revolution: 2e-14 m, 2e-13 rad)."""
    need("exudyn")
    T = _period()
    ds = backends.create("exudyn", _rigid_benchmark(None)).simulate(t_end=T / 2, dt=T / 200)
    assert float(np.abs(ds.rigid_x).max()) > 0.1                      # the slider moves (0.13 ... 0.17 m)
    assert float(np.abs(ds.x).max()) < 1e-10 and float(np.abs(ds.y).max()) < 1e-10
    assert float(np.abs(ds.rz).max()) < 1e-10


@pytest.mark.exudyn
def test_exudyn_rigid_body_carries_the_member_and_its_hinge_masses():
    """The rod's rigid body: its mass and centroidal inertia from the model (0.21 kg, 2.5e-4 kg m²,
    centroid 0.06 m), and with 0.05 kg per hinge the crank pin's mass (on rod.start, point a of the
    ideal pin) folded in as a point mass; the clearance slider's mass stays with its block."""
    need("exudyn")
    from flexchaos.backends.exudyn.build import rigid_body_inertia
    model = load_model("clearance_slider_crank")
    rod = model.member("rod")
    assert rigid_body_inertia(model, rod) == pytest.approx((0.21, 0.06, 2.5e-4))
    d = model.model_dump(mode="json")
    d["bearings"]["mass_per_hinge"] = 0.05
    heavy = validate_model(d)
    m, x, J = rigid_body_inertia(heavy, heavy.member("rod"))
    assert m == pytest.approx(0.26) and x == pytest.approx(0.21 * 0.06 / 0.26)
    assert J == pytest.approx(2.5e-4 + 0.21 * (0.06 - x) ** 2 + 0.05 * x ** 2)
    system = backends.create("exudyn", heavy).dynamical_system(t_end=1e-4, dt=1e-5)
    node, body, xc = system.sysm.rigid_bodies["rod"]
    assert system.mbs.GetObjectParameter(body, "mass") == pytest.approx(0.26) and xc == pytest.approx(x)
    block = system.sysm.blocks["slider"]
    masses = [system.mbs.GetObject(i) for i in range(system.mbs.systemData.NumberOfObjects())]
    assert any(o["objectType"] == "MassPoint2D" and int(o["nodeNumber"]) == int(block) and o["mass"] == 0.14
               for o in masses)
    # the animation's stations on the body's frame: the rod end at top dead centre
    np.testing.assert_allclose(system.station_positions()[-1], [0.17, 0.0], atol=1e-12)
    # the blow-up check bounds translations and rates, not the angles that turn without bound
    # (the crank hub passes 1000 rad after 1.9 s at 5000 rpm)
    from flexchaos.errors import DivergenceError
    x = system.get_state()
    hub = int(system.sd.GetNodeLTGODE2(system.sysm.hub_nodes["crank_motor"])[2])
    system.set_state(np.r_[x[:hub], 2e3, x[hub + 1:]])
    system._check()
    system.set_state(np.r_[x[:hub + 1], 2e3, x[hub + 2:]])
    with pytest.raises(DivergenceError, match="blew up"):
        system._check()


@pytest.mark.exudyn
def test_exudyn_all_rigid_benchmark_first_impacts_are_the_references():
    """The chaotic control (c = 0.5 mm, 5000 rpm) over one revolution from the centred journal:
    the first three impacts, before the rattling amplifies round-off, against the reference ODE
    (validation/clearance_reference.py, located contact starts). Measured: start times within
    1e-7 s (1.6e-4 of the third's), v⁻ within 3e-4, peak forces within 2e-3; the bounds are
    those of fe at the same internal step against the same reference (docs/clearance.md: 1e-3,
    2.5e-3, 2.8e-3 for the second impact at 1e-6 ... 2.5e-6 s: the located reference against
    unlocated steps of 1.25e-6 s)."""
    need("exudyn")
    from flexchaos.validation.bench.clearance_chaos import CHAOTIC, ReferenceSource
    T = _period()
    ds = backends.create("exudyn", _rigid_benchmark(CHAOTIC)).simulate(t_end=T, dt=T / 200)
    ref = ReferenceSource(CHAOTIC).ref.run(T, T / 200).impacts          # (t, v⁻, ., ., F_max)
    assert ds.sizes["impact"] >= 20 and len(ref) >= 20                  # rattling (measured 31 and 28)
    t, v, f = (ds[k].values[:3] for k in ("impact_time", "impact_velocity", "impact_peak_force"))
    np.testing.assert_allclose(t, ref[:3, 0], rtol=1e-3)
    np.testing.assert_allclose(v, ref[:3, 1], rtol=3e-3)
    np.testing.assert_allclose(f, ref[:3, 4], rtol=5e-3)


@pytest.mark.exudyn
def test_exudyn_all_rigid_benchmark_periodic_control_is_the_references():
    """The periodic control (c = 0.05 mm): the same four impacts in the first revolution as the
    reference (measured within 6e-7 s), then the journal stays on the wall; the third
    revolution's mean, least and largest normal force within 1 %, 3 % and 1 % of the
    reference's (measured 0.4 %, 1.2 %, 0.1 %: the two are still settling, both to the long-run
    mean of 1481 N). Not chaotic, so the comparison is of one trajectory."""
    need("exudyn")
    from flexchaos.validation.bench.clearance_chaos import PERIODIC, ReferenceSource
    T = _period()
    ds = backends.create("exudyn", _rigid_benchmark(PERIODIC)).simulate(t_end=3 * T, dt=T / 200)
    run = ReferenceSource(PERIODIC).ref.run(3 * T, T / 200)
    np.testing.assert_allclose(ds.impact_time.values, run.impacts[:, 0], atol=2e-6)
    fn, delta = ds.contact_fn.values[:, 0], ds.contact_delta.values[:, 0]
    assert (delta[201:] > 0).all() and (run.delta[201:] > 0).all()      # revolutions 2 and 3 on the wall
    last = slice(401, 601)
    assert fn[last].mean() == pytest.approx(run.fn[last].mean(), rel=0.01)
    assert fn[last].min() == pytest.approx(run.fn[last].min(), rel=0.03)
    assert fn[last].max() == pytest.approx(run.fn[last].max(), rel=0.01)


@pytest.mark.exudyn
def test_exudyn_system_sample_is_the_simulation_at_the_sampled_steps():
    """sample() (the strided record of the bench's long runs) is one solver run with the
    connectors' sensors: on the all-rigid benchmark at 200 output steps per revolution (48
    internal contact steps each), every 5th sample and the impact table equal the response's
    bit for bit."""
    need("exudyn")
    _assert_sample_is_the_simulation("exudyn", min_impacts=10, check_time=True)


def _assert_sample_is_the_simulation(backend, *, min_impacts, check_time=False):
    """100 output steps at T/200 of the all-rigid benchmark: every 5th sample of the system's
    sample() and its impact table equal simulate()'s bit for bit (and its times, ``check_time``)."""
    dt = _period() / 200
    sim = backends.create(backend, load_model("clearance_slider_crank"))
    ds = sim.simulate(t_end=100 * dt, dt=dt)
    rec = sim.dynamical_system(t_end=100 * dt, dt=dt).sample(100 * dt, 5)
    k = np.arange(5, 101, 5)
    if check_time:
        np.testing.assert_allclose(rec["t"], ds.time.values[k], rtol=0, atol=1e-15)
    for key in ("ex", "ey", "delta", "fn"):
        np.testing.assert_array_equal(rec[key][:, 0], ds[f"contact_{key}"].values[k, 0])
    cols = ("impact_joint", "impact_time", "impact_velocity", "impact_peak_force")
    imp = np.column_stack([ds[c].values for c in cols])
    assert len(imp) >= min_impacts
    np.testing.assert_array_equal(rec["impacts"][:, :4], imp)


def exudyn_sensor_writes(t0, steps, h, period, chunk=1 << 20):
    """Step indices at which Exudyn 1.13 writes a sensor with ``sensors.writePeriod = period``
    over a run of ``steps`` steps of ``h`` from ``t0`` (a pure-Python model of its rule, checked
    against Exudyn below): the step's time is a running sum of the step size (end time − start
    time)/steps, a step that would end after the end time ending at it; the write target starts at the start time
    and grows by the period at every write (never re-based on the time written); a step is
    written when its time is at least the target − 1e-10 s, and so is the first and the last.
    The running sums are taken in chunks (numpy's cumulative sum adds in sequence)."""
    t1 = t0 + steps * h
    hs = (t1 - t0) / steps
    writes, target, t, done = [0], t0 + period, t0, 0
    while done < steps:
        n = min(chunk, steps - done)
        ts = np.cumsum(np.r_[t, np.full(n, hs)])[1:]
        np.minimum(ts, t1, out=ts)
        while True:
            j = int(np.searchsorted(ts, target - 1e-10))     # first step with t - target >= -1e-10
            if j >= n:
                break
            writes.append(done + 1 + j)
            target += period
        t, done = ts[-1], done + n
    if writes[-1] != steps:
        writes.append(steps)
    return np.array(writes)


def _point_mass_writes(t0, steps, h, period):
    """The steps at which Exudyn itself writes a sensor: a free point mass, generalized-α."""
    import exudyn as exu
    from exudyn.itemInterface import MassPoint2D, NodePoint2D, SensorNode
    mbs = exu.SystemContainer().AddSystem()
    n = mbs.AddNode(NodePoint2D(referenceCoordinates=[0, 0], initialVelocities=[1.0, 0]))
    mbs.AddObject(MassPoint2D(mass=1.0, nodeNumber=n))
    sensor = mbs.AddSensor(SensorNode(nodeNumber=n, storeInternal=True, writeToFile=False,
                                      outputVariableType=exu.OutputVariableType.Position))
    times = [t0]
    mbs.SetPreStepUserFunction(lambda mbs, t: times.append(t) or True)     # every step's end time
    mbs.Assemble()
    s = exu.SimulationSettings()
    s.timeIntegration.startTime, s.timeIntegration.endTime = t0, t0 + steps * h
    s.timeIntegration.numberOfSteps, s.timeIntegration.verboseMode = steps, 0
    s.solution.file.write = False
    s.solution.sensors.writePeriod = period
    mbs.SolveDynamic(s, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    written = np.asarray(mbs.GetSensorStoredData(sensor))[:, 0]
    return np.searchsorted(np.array(times), written), written, np.array(times)


#: the sensors' write period the exudyn backend used (a hair shorter than the sample interval)
OLD_PERIOD_FACTOR = 1.0 - 1e-7


@pytest.mark.exudyn
def test_exudyn_sensor_write_rule_explains_the_long_record_failure():
    """Why a 1000-revolution record at 3000 rpm (20 s, 1.6e7 internal steps) failed with
    'sensor samples do not match the sampling grid (worst offset 9.88e-05 s)' while 150
    revolutions worked: Exudyn's write target grows by the write period from the start time,
    and the period the backend set, (1 − 1e-7) of the sample interval, made it fall behind the
    grid by 1e-7 of the elapsed time; once that (with the running time sum's own lead) is
    h − 1e-10 (after 12.47 s, 9.97e6 steps, at h = 1.25e-6 s), every
    sample is written one internal step early, and the nearest sample to a grid time is the next
    one, dt − h = 9.875e-5 s away. The model of the rule (``exudyn_sensor_writes``) is first
    held to Exudyn's own writes (the same steps and times) where it matters: a period 1e-3 short
    (a slip within 1000 steps) and a start at 1e4 s (whose running time sum drifts 8e-9 s in
    2e4 steps)."""
    need("exudyn")
    for t0, steps, h, period in [(0.0, 20000, 1e-3, 10e-3 * (1 - 1e-3)), (1e4, 20000, 1.25e-6, 60e-6 * OLD_PERIOD_FACTOR),
                                 (1.2, 20000, 1.25e-6, 60e-6 * OLD_PERIOD_FACTOR)]:
        k, written, times = _point_mass_writes(t0, steps, h, period)
        np.testing.assert_array_equal(written, times[k])                 # every write is a step's time
        np.testing.assert_array_equal(k, exudyn_sensor_writes(t0, steps, h, period))
    assert len(np.unique(np.diff(exudyn_sensor_writes(0.0, 20000, 1e-3, 10e-3 * (1 - 1e-3))[:-1]))) == 2   # 10 and 9
    # the record of the report: 3000 rpm (T = 0.02 s), 200 samples per revolution (dt = 1e-4 s, 80
    # internal steps of 1.25e-6 s), after 100 revolutions of transient
    T, h, n = 0.02, 1.25e-6, 80
    dt = n * h
    for revs, slips in ((150, False), (1000, True)):
        w = exudyn_sensor_writes(100 * T, revs * 200 * n, h, dt * OLD_PERIOD_FACTOR)[1:-1]
        grid = n * np.arange(1, len(w) + 1)
        early = np.nonzero(w != grid)[0]
        assert bool(early.size) == slips
        if slips:
            assert np.all(w[early] == grid[early] - 1)                  # one internal step early, from here on
            np.testing.assert_array_equal(early, np.arange(early[0], len(w)))
            assert grid[early[0]] * h == pytest.approx(12.47, abs=0.01)
            # 1e-7 of the elapsed steps is h at 1e7; the running time sum, 3e-9 s ahead of k·h by
            # then, brings the slip 2.6e5 steps earlier
            assert 0.99e7 < grid[early[0]] <= 1e7
            # the old check: the first stored time at or after each grid time (less 0.01 h)
            stamps = 100 * T + np.r_[w, w[-1] + n] * h
            t = 100 * T + grid * h
            j = np.searchsorted(stamps, t - 0.01 * h)
            assert f"{np.abs(stamps[j] - t).max():.3g}" == "9.88e-05"


@pytest.mark.exudyn
def test_exudyn_samples_by_step_count_where_sensor_writes_slip():
    """simulate() and sample() take their samples by step count (StepSampler), not by Exudyn's
    sensor write period. The slip of the old period needed the write target h − 1e-10 s behind
    the grid: 1e7 internal steps at the contact step (above), 1037 samples of 48 steps at
    h = 1.005e-10 s (the rule's model), where the old code refused both runs ('sensor samples
    do not match the output grid ... 1.01e-10 s', '... sampling grid ... 4.72e-09 s'). Here
    they run: 1100 samples exactly on the grid, the sampled run's the simulation's at the
    sampled steps bit for bit."""
    need("exudyn")
    h, n_out = 1.005e-10, 1100
    dt = 48 * h
    w = exudyn_sensor_writes(0.0, n_out * 48, h, dt * OLD_PERIOD_FACTOR)[1:-1]
    assert np.nonzero(w != 48 * np.arange(1, len(w) + 1))[0][0] < n_out     # the old period slips here
    sim = backends.create("exudyn", load_model("clearance_slider_crank"), contact_step=h)
    ds = sim.simulate(t_end=n_out * dt, dt=dt)
    system = sim.dynamical_system(t_end=n_out * dt, dt=dt)
    assert sim.internal_step(system.settings) == h
    rec = system.sample(n_out * dt, 1)
    assert ds.sizes["time"] == n_out + 1 and len(rec["t"]) == n_out
    np.testing.assert_array_equal(rec["t"], np.arange(1, n_out + 1) * 48 * h)
    for key in ("ex", "ey", "delta", "fn"):
        np.testing.assert_array_equal(rec[key][:, 0], ds[f"contact_{key}"].values[1:, 0])
    assert np.ptp(rec["ex"]) > 0                                     # the journal moves


@pytest.mark.slow
@pytest.mark.exudyn
def test_exudyn_record_beyond_ten_million_steps_stays_on_the_grid():
    """The condition of the long-record failure itself: a record of the periodic control over
    1050 revolutions at 200 output steps of 48 internal steps (1.008e7 steps, 12.6 s; the old
    write period slipped from step 9.97e6, revolution 1039). Its once-per-revolution samples
    repeat (the journal on the wall, the same phase every revolution) across the whole record to
    1e-10 m, where one internal step moves the journal by 8.7e-8 m at that phase (measured). The
    run's last state was the one off (3.5e-8 m) until every step was one of the plan (Exudyn cut
    the last short by its time sum's lead, 2.6e-9 s, while the motor turned a step's angle in
    it: StepClock). About 11 minutes on the shared machine."""
    need("exudyn")
    from flexchaos.validation.bench.clearance_chaos import PERIODIC
    T, revs = _period(), 1050
    dt = T / 200
    sim = backends.create("exudyn", _rigid_benchmark(PERIODIC))
    system = sim.dynamical_system(t_end=(revs + 1) * T, dt=dt)
    assert round(dt / sim.internal_step(system.settings)) == 48
    rec = system.sample(revs * 200 * dt, 200)
    e = np.c_[rec["ex"][:, 0], rec["ey"][:, 0]]
    assert len(e) == revs
    late = e[20:]                                  # after the transient
    assert np.abs(late - late[0]).max() < 1e-10


@pytest.mark.exudyn
def test_exudyn_symbolic_contact_force_is_the_python_law():
    """contact_function="symbolic" (backends/contact.py's law in Exudyn's symbolic expressions):
    the same force as the Python user function at random offsets, rates and committed states
    (free flight, a contact starting in the step, one under way), and on the all-rigid benchmark
    the same impacts over a quarter revolution. The two copies of the law round differently
    (1e-12 relative) and the chaotic control amplifies that impact by impact; measured
    (2026-12-17): 0 at the first impact, 1e-11 at the third, 3e-10 at the seventh, 2e-9 at the
    eighth. So the first three impacts are held to 1e-10 and the rest to 1e-7 (50 times the
    largest measured)."""
    need("exudyn")
    from flexchaos.errors import SimulationError
    from flexchaos.validation.bench.clearance_chaos import CHAOTIC
    T = _period()
    model = _rigid_benchmark(CHAOTIC)
    sim = backends.create("exudyn", model, contact_function="symbolic")
    system = sim.dynamical_system(t_end=T / 4, dt=T / 200)
    c = system.sysm.contacts[0]
    fn, var = c.symbolic
    rng = np.random.default_rng(0)
    zero = [0.0] * 3
    n_force = 0
    for _ in range(500):
        e, v = list(rng.normal(size=2) * 6e-4) + [0.0], list(rng.normal(size=2)) + [0.0]
        c.restore(abs(rng.normal()), rng.choice([-1e-5, 0.0, 1e-6]), rng.normal())
        py = np.array(c.user_function(None, 0.0, 0, e, v, zero, zero, zero))
        sym = np.array(fn.Evaluate(system.mbs, 0.0, 0, e, v, zero, zero, zero))
        np.testing.assert_allclose(sym, py, rtol=1e-12, atol=1e-9)
        n_force += bool(py.any())
    assert n_force > 100
    system.set_state(system.get_state())          # back to the start (the memory was overwritten)
    c.restore(0.0, -5e-4, 0.0)                     # centred: no contact before
    calls = c.calls
    rec = system.sample(T / 4, 1)
    ds = backends.create("exudyn", model).simulate(t_end=T / 4, dt=T / 200)
    assert settings_of(ds)["contact_user_function_calls"] > 0 and c.calls == calls     # no Python calls
    assert len(rec["impacts"]) == ds.sizes["impact"] >= 3
    python_law = np.column_stack([ds[k].values for k in ("impact_time", "impact_velocity", "impact_peak_force")])
    np.testing.assert_allclose(rec["impacts"][:3, 1:4], python_law[:3], rtol=1e-10)
    np.testing.assert_allclose(rec["impacts"][:, 1:4], python_law, rtol=1e-7)
    with pytest.raises(SimulationError, match="contact_function must be"):
        backends.create("exudyn", model, contact_function="numba")


@pytest.mark.exudyn
def test_exudyn_refuses_what_the_rigid_body_cannot_carry():
    """Friction on the all-rigid benchmark's clearance (named with its coefficient) and a weld
    (``rigid`` joint) to an unclamped rigid member are refused when the backend is created (the
    friction was refused only at simulate()), not built otherwise; friction 0 builds."""
    need("exudyn")
    with pytest.raises(UnsupportedFeature, match=r"backend 'exudyn' cannot build model 'clearance_slider_crank': "
                                                 r"clearance joint 'slider' has friction 0.1: the friction's moments"):
        backends.create("exudyn", _rigid_benchmark({"friction": 0.1}))    # up front, not at simulate
    backends.create("exudyn", _rigid_benchmark({"friction": 0.0}))
    d = load_model("clearance_slider_crank").model_dump(mode="json")
    d["members"].append({"name": "arm", "length": 0.05, "mass": 0.1, "rigid": True})
    d["linkage"]["joints"].append({"name": "weld", "type": "rigid", "a": "rod.end", "b": "arm.start", "angle_deg": 90.0})
    with pytest.raises(UnsupportedFeature, match=r"rigid joint 'weld' \(rod.end - arm.start\) welds an unclamped"):
        backends.create("exudyn", validate_model(d))                   # up front, not at simulate


@pytest.mark.mujoco
def test_mujoco_weighs_the_rates_by_the_motor_speed_without_an_elastic_mode():
    """The all-rigid benchmark has no elastic frequency: the Benettin norm's rate weight is 1/ω of
    the crank, as in fe (it was an IndexError; unit weights gave a spurious +3200 1/s on both
    controls)."""
    need("mujoco")
    import math
    model = load_model("clearance_slider_crank")
    T = 2 * math.pi / model.trajectory.omega
    system = backends.create("mujoco", model).dynamical_system(t_end=T, dt=T / 2000)
    w = system.state_weights()
    assert np.all(np.isfinite(w))
    np.testing.assert_allclose(np.unique(w[w > 0]), sorted([1.0, 1.0 / model.trajectory.omega]))


@pytest.mark.mujoco
def test_mujoco_rod_refuses_clearances():
    need("mujoco")
    d = load_model("bench_slider_crank").model_dump(mode="json")
    d["members"][0]["rigid"] = False             # the rod approximation builds no rigid members
    d["members"][0]["second_moment"] = d["members"][1]["second_moment"]
    d["linkage"]["joints"][3]["clearance"] = {"radial": 5e-4, "stiffness": 6.95e10, "restitution": 0.9}
    with pytest.raises(UnsupportedFeature, match=r"rod approximation does not build clearance joints \(slider\)"):
        backends.create("mujoco", validate_model(d), approximation="rod")


@pytest.mark.mujoco
def test_mujoco_friction_acts_and_the_state_carries_the_impact_memory():
    """Friction 0.1 on a 5 mm journal in the crank pin (moments through mj_applyFT): the run
    converges with contacts on; a run restored from mj_getState (userdata: the approach velocity
    and the last penetration) continues bit for bit."""
    need("mujoco")
    sim = backends.create("mujoco", loose_slider_crank(5e-4, 6.95e10, joint=1, friction=0.1, journal_radius=0.005))
    ds = sim.simulate(t_end=0.002, dt=1e-5)
    assert float(ds.contact_fn.max()) > 100 and (ds.contact_delta.values > 0).any()
    system = sim.dynamical_system(t_end=0.002, dt=1e-5)
    system.advance(5e-4)
    _assert_restores_bit_for_bit(system)


@pytest.mark.mujoco
def test_mujoco_builds_the_all_rigid_benchmark():
    """Flores & Ambrósio 2004's rigid slider-crank (rigid rod held by the crank pin and the
    clearance slider): it runs, the journal flies and hits (no elastic mode to check the step
    against; the contact step sets it). Penetration: the Hertz peak of the 0.14 kg block hitting
    at v = sqrt(2 a c) ≈ 4.5 m/s (a ≈ 2e4 m/s² at 5000 rpm) is (5 m v²/4K)^0.4 ≈ 76 µm; measured
    75 µm in the first 3 ms."""
    need("mujoco")
    ds = backends.create("mujoco", load_model("clearance_slider_crank")).simulate(t_end=0.003, dt=1e-5)
    delta = ds.contact_delta.values[:, 0]
    assert (delta <= 0).any() and (delta > 0).any() and delta.max() < 0.25 * 5e-4
    assert settings_of(ds)["damping_delivered"]["note"].startswith("all members rigid")


@pytest.mark.mujoco
def test_mujoco_system_sample_is_the_simulation_at_the_sampled_steps():
    """sample() (the strided record of the bench's long runs) steps and samples as simulate():
    on the all-rigid benchmark at 200 output steps per revolution (60 internal contact steps
    each), every 5th sample and the impact table equal the response's bit for bit."""
    need("mujoco")
    _assert_sample_is_the_simulation("mujoco", min_impacts=3)


@pytest.mark.exudyn
def test_exudyn_clock_is_the_step_count(monkeypatch):
    """The motor angles are computed from the step count times h, not from Exudyn's solver time
    (a running sum of step sizes: 1e-17 s off the grid after two steps, 5e-12 s after 4e5, so
    that the periodic control's once-per-revolution samples drifted with it and its 0-1 test was
    undecided, docs/bench.md): every time the motion table is read at is a grid point k·h exactly,
    over runs made as one and as several ``advance`` and ``sample`` calls, and the system's time
    after them is the grid point of the steps taken."""
    need("exudyn")
    import math
    from flexchaos.backends.exudyn import simulator as S
    from flexchaos.validation.bench.clearance_chaos import PERIODIC
    model = _rigid_benchmark(PERIODIC)
    T = 2 * math.pi / model.trajectory.omega
    seen = []
    real = S.Hermite.__call__

    def logged(self, t):
        seen.append(t)
        return real(self, t)
    monkeypatch.setattr(S.Hermite, "__call__", logged)
    sim = backends.create("exudyn", model)
    system = sim.dynamical_system(t_end=T / 2, dt=T / 200)
    h = sim.internal_step(system.settings)
    n = round(T / 200 / h)                                # internal steps per output step
    system.advance(100 * n * h)
    for _ in range(3):
        system.advance(20 * n * h)
    rec = system.sample(40 * n * h, 4)
    monkeypatch.undo()
    seen = np.array(seen[1:])                              # [0]: the initial accelerations' t = 0
    assert seen.size >= 200 * n
    np.testing.assert_array_equal(seen, np.round(seen / h) * h)
    assert system.time == 200 * n * h
    np.testing.assert_array_equal(rec["t"], (160 * n + 4 * n * np.arange(1, 11)) * h)


@pytest.mark.exudyn
@pytest.mark.parametrize("t0", [1e4, 1e5], ids=["last-step-cut", "extra-step"])
def test_exudyn_clock_is_the_step_count_where_exudyns_time_drifts(monkeypatch, t0):
    """The motor angles are read at the step count times h however far Exudyn's own time has
    drifted, and the run is its planned steps of h: 4032 steps from t0 (the table read at the
    grid point nearest t − t0: the planned motion), where the running sum of steps gains 4e-13 s
    a step (t0 = 1e4 s: Exudyn cut the last step short by 1.7e-9 s, while the motor turned a
    whole step's angle in it) or loses 4e-12 s (1e5 s: 0.01 h within 3000 steps, from where the
    0.01 h window of ``on_grid`` gave Exudyn's time back, and 2e-8 s by the end, so that Exudyn
    added a step of that length). Every time the table is read at is k·h exactly, one per step,
    and the journal's offset at the end is the run's from t = 0 to 1e-10 m (measured 2e-12 and
    7e-12 m; the old clock and end: 2.4e-8 and 2.9e-7 m)."""
    need("exudyn")
    import math
    from flexchaos.backends.exudyn import simulator as S
    from flexchaos.validation.bench.clearance_chaos import PERIODIC
    model = _rigid_benchmark(PERIODIC)
    T = 2 * math.pi / model.trajectory.omega
    sim = backends.create("exudyn", model)
    shifted, plain = (sim.dynamical_system(t_end=T / 2, dt=T / 200) for _ in range(2))
    h = shifted.h
    n = round(T / 200 / h)
    k0 = round(t0 / h)
    x = shifted.get_state()
    x[-1] = k0 * h
    shifted.set_state(x)
    seen = []
    real = S.Hermite.__call__

    def logged(self, t):
        if t > 1.0:
            seen.append(t)
            t = (round(t / h) - k0) * h
        return real(self, t)
    monkeypatch.setattr(S.Hermite, "__call__", logged)
    shifted.advance(84 * n * h)
    monkeypatch.undo()
    plain.advance(84 * n * h)
    seen = np.array(seen)
    assert seen.size == 84 * n + 1                                   # the restart's reading, then one per step
    k = np.round(seen / h)
    np.testing.assert_array_equal(k, k0 + np.arange(k.size))
    np.testing.assert_array_equal(seen, k * h)
    np.testing.assert_allclose(shifted.offset(), plain.offset(), rtol=0, atol=1e-10)


@pytest.mark.mujoco
def test_mujoco_clock_is_the_step_count_whatever_the_blocks():
    """The run's clock (from which the servo references are computed) is the step count times h:
    3000 internal steps taken as one block or as three give the same state bit for bit and the
    time 3000 h. With MuJoCo's accumulated d.time each block started from a clock that had
    gathered round-off (5e-12 s after 1.2e6 steps), so the periodic control's once-per-revolution
    samples drifted with it (docs/bench.md: they spread 7e-13 m over 80 revolutions, and the
    surrogate test rejected that drift; 7e-14 m with this clock)."""
    need("mujoco")
    import math
    model = load_model("clearance_slider_crank")
    T = 2 * math.pi / model.trajectory.omega
    sim = backends.create("mujoco", model)
    one, three = (sim.dynamical_system(t_end=T / 2, dt=T / 200) for _ in range(2))
    h = one.run.h
    one.run.advance(3000)
    for _ in range(3):
        three.run.advance(1000)
    assert one.time == three.time == 3000 * h
    np.testing.assert_array_equal(one.get_state(), three.get_state())
    assert one.approach_velocities().shape == (1,)
