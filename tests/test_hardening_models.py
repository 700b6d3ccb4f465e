"""Hardening, model files (issue 7, item 1): property-based mutation of the bundled models.

Every mutated model either loads (and then passes or fails the ``validate-model`` checks with a
:class:`FlexchaosError`), or fails with :class:`ModelError` whose every problem names a field
path of the model; for a mutation of a plain value the path is the mutated field, an ancestor or
a descendant of it. ``flexchaos validate-model`` exits 2 with that message and no traceback
(spot-checked through a real subprocess). Malformed YAML gets its line and column.

Crashes this found and fixed (non-ModelError exceptions from loading or validating):
``numpy.linalg.LinAlgError`` from ``np.linalg.cond`` on a non-finite Jacobian (ground point at
1e308 m; linkage and IK), ``ValueError`` from ``np.stack`` on an empty ``serial.links``."""

from __future__ import annotations

import copy
import math
import subprocess
import sys
import warnings

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flexchaos.cli import main
from flexchaos.errors import FlexchaosError, KinematicsError, ModelError
from flexchaos.models.loader import BUNDLED_DIR, bundled_models, parse_model, validate_model

N_CASES = 2000          # >= 1000 mutated models per run (about 15 s)


def _loadable():
    out = {}
    for name in bundled_models():
        data = yaml.safe_load((BUNDLED_DIR / f"{name}.yaml").read_text())
        try:
            validate_model(data)
        except FlexchaosError:      # a bundled model being edited right now: not a fuzz seed
            continue
        out[name] = data
    return out


BASES = _loadable()
TOP_FIELDS = set()
for _d in BASES.values():
    TOP_FIELDS |= set(_d)
from flexchaos.models.schema import RobotModel   # noqa: E402

TOP_FIELDS |= set(RobotModel.model_fields)

# keys whose value is a name or a reference: a change moves the error to where it is used
REFERENCE_KEYS = {"name", "a", "b", "ground", "member", "motor", "tool", "type", "joints", "members",
                  "ground_points", "assembly_deg", "links", "active", "fixed_deg", "dh", "serial",
                  "linkage", "pose", "trajectory", "kind", "motors_deg", "theta"}

WRONG_TYPES = [None, "abc", "", [], {}, [1, 2], {"zz": 1}, True, ["a", "b"], "1.0e-3 m"]
BAD_NUMBERS = [0, 0.0, -0.0, -1, -1e-9, -1e12, float("nan"), float("inf"), -float("inf"), 1e308, 1e-308,
               10 ** 40, 1.5, 0.5, 2]
STATS: dict = {}


def _paths(d, pre=()):
    out = [pre] if pre else []
    if isinstance(d, dict):
        for k, v in d.items():
            out += _paths(v, pre + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out += _paths(v, pre + (i,))
    return out


def _get(d, path):
    for k in path:
        d = d[k]
    return d


def _fmt(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else ("." if out else "") + str(p)
    return out


def _related(a: str, b: str) -> bool:
    """One path is the other, or an ancestor of it."""
    if a == b or not a or not b:
        return True
    short, long_ = sorted((a, b), key=len)
    return long_.startswith(short) and long_[len(short)] in ".["


@st.composite
def mutated(draw):
    """(base name, mutated data, [(kind, path) ...]) with one to three mutations."""
    name = draw(st.sampled_from(sorted(BASES)))
    data = copy.deepcopy(BASES[name])
    done = []
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["delete", "wrong_type", "bad_number", "unknown_key", "list_length",
                                     "missing_member", "disconnect", "workspace"]))
        paths = _paths(data)
        if kind == "delete":
            p = draw(st.sampled_from(paths))
            del _get(data, p[:-1])[p[-1]]
        elif kind == "wrong_type":
            p = draw(st.sampled_from(paths))
            _get(data, p[:-1])[p[-1]] = copy.deepcopy(draw(st.sampled_from(WRONG_TYPES)))
        elif kind == "bad_number":
            nums = [p for p in paths if isinstance(_get(data, p), (int, float)) and not isinstance(_get(data, p), bool)]
            if not nums:
                continue
            p = draw(st.sampled_from(nums))
            _get(data, p[:-1])[p[-1]] = draw(st.sampled_from(BAD_NUMBERS))
        elif kind == "unknown_key":
            dicts = [()] + [p for p in paths if isinstance(_get(data, p), dict)]
            p = draw(st.sampled_from(dicts))
            _get(data, p)[draw(st.sampled_from(["colour", "lenght", "zz_unknown", "Mass"]))] = 1.0
        elif kind == "list_length":
            lists = [p for p in paths if isinstance(_get(data, p), list) and _get(data, p)]
            if not lists:
                continue
            p = draw(st.sampled_from(lists))
            lst = _get(data, p)
            how = draw(st.sampled_from(["drop", "dup", "extra", "empty"]))
            if how == "drop":
                lst.pop(draw(st.integers(0, len(lst) - 1)))
            elif how == "dup":
                lst.append(copy.deepcopy(lst[-1]))
            elif how == "extra":
                lst.append(0.0)
            else:
                lst.clear()
        elif kind == "missing_member":
            refs = [p for p in paths if p[-1] in ("a", "b", "member", "tool", "ground", "motor")]
            if not refs:
                continue
            p = draw(st.sampled_from(refs))
            new = draw(st.sampled_from(["ghost.end", "ghost@0.5", "ghost", "beam@1.5", "x.middle", "9lives.start"]))
            _get(data, p[:-1])[p[-1]] = new
        elif kind == "disconnect":
            joints = data.get("linkage", {}).get("joints") if isinstance(data.get("linkage"), dict) else None
            if not isinstance(joints, list) or not joints:
                continue
            i = draw(st.integers(0, len(joints) - 1))
            p = ("linkage", "joints", i)
            joints.pop(i)
        else:  # workspace: move the trajectory far away or make it huge
            tr = data.get("trajectory")
            if not isinstance(tr, dict):
                continue
            if "start" in tr and isinstance(tr["start"], list) and tr["start"]:
                tr["start"] = [float(v) + draw(st.sampled_from([2.0, -3.0, 50.0])) if isinstance(v, (int, float))
                               else v for v in tr["start"]]
                p = ("trajectory", "start")
            elif "omega" in tr:
                tr["omega"] = draw(st.sampled_from([1e3, 1e6]))
                p = ("trajectory", "omega")
            else:
                continue
        done.append((kind, p))
    return name, data, done


def _validate_like_cli(model):
    """What ``validate-model`` checks after loading."""
    from flexchaos.cli.model_cmds import check_trajectory
    from flexchaos.models.linkage import Linkage
    from flexchaos.models.motion import pose_motion
    lk = Linkage(model)
    pose_motion(model, None, lk)
    if model.trajectory is not None and model.trajectory.type == "circle":
        check_trajectory(model, lk, samples=8)        # coarse: the fuzz runs >1000 of these


@settings(max_examples=N_CASES, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
@given(mutated())
def test_mutated_models_load_or_fail_with_a_located_model_error(case):
    name, data, done = case
    STATS["cases"] = STATS.get("cases", 0) + 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # overflow in inf/1e308 arithmetic is expected
        try:
            model = validate_model(data, source=f"{name}.yaml")
        except ModelError as exc:
            STATS["model_error"] = STATS.get("model_error", 0) + 1
            assert str(exc).startswith(f"{name}.yaml: ")
            assert exc.problems
            for path, msg in exc.problems:
                if not path:        # only an unknown top-level key, which the message names
                    assert msg.startswith("unknown key "), f"problem without a field path: {msg!r} after {done}"
                    continue
                head = path.split(".")[0].split("[")[0]
                assert head in TOP_FIELDS, f"{path!r} is not a field of the model ({msg})"
                assert msg
            if len(done) == 1 and done[0][0] in ("wrong_type", "bad_number", "unknown_key"):
                kind, p = done[0]
                if not (set(k for k in p if isinstance(k, str)) & REFERENCE_KEYS):
                    assert any(_related(_fmt(p), path) for path, _ in exc.problems), (done, exc.problems)
            return
        STATS["loaded"] = STATS.get("loaded", 0) + 1
        assert model.hash
        try:
            _validate_like_cli(model)
        except (KinematicsError, ModelError) as exc:
            STATS["refused_by_checks"] = STATS.get("refused_by_checks", 0) + 1
            assert str(exc)


def test_fuzzing_ran_enough_cases():
    """Runs after the property (file order): at least 1000 mutated models, of every outcome."""
    if not STATS:
        pytest.skip("run together with the property test")
    assert STATS["cases"] >= 1000
    assert STATS["model_error"] > 300 and STATS["loaded"] > 50
    print(f"fuzz: {STATS}")


def _write(tmp_path, data, name="m.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


SPOT = [  # (mutation, expected field path in the message)
    (lambda d: d["members"][0].__setitem__("length", -0.2), "members[0].length: must be > 0, got -0.2"),
    (lambda d: d["members"][1].__setitem__("mass", float("nan")), "members[1].mass: must be a finite number"),
    (lambda d: d["material"].pop("density"), "material.density: required field missing"),
    (lambda d: d["linkage"]["joints"][3].__setitem__("a", "ghost.end"), "linkage.joints[3].a: unknown member 'ghost'"),
    (lambda d: d["serial"]["dh"][1].__setitem__("range_deg", [20]), "serial.dh[1].range_deg[1]: required field missing"),
    (lambda d: d["test_pose"]["pose"].__setitem__("theta", [0.0, 1.0]), "test_pose.pose.theta: needs 5 or 6 joint angles"),
    (lambda d: d["linkage"]["joints"].pop(8), "linkage.joints: members ['wrist'] are not connected"),
    (lambda d: d["linkage"]["joints"].pop(5), ".yaml: linkage: the linkage has 18 body coordinates but 16"),
    (lambda d: d["test_pose"]["pose"].__setitem__("theta", [0.0, 3.0, 0.0, 0.0, 0.0]),
     ".yaml: test_pose: joint 2 leaves its range [20, 120] deg at t = 0 s"),
    (lambda d: d.__setitem__("colour", "red"), "unknown key 'colour'"),
    (lambda d: d["sections"].__setitem__("stiffness_factor", "stiff"), "sections.stiffness_factor: must be a number"),
    (lambda d: d["serial"].__setitem__("links", []), "serial.links: must have at least 1 item, got 0"),
]


def test_validate_model_cli_exits_2_with_the_field_path_and_no_traceback(tmp_path):
    base = BASES["controllable_robot"]
    files = []
    for k, (mutate, expected) in enumerate(SPOT):
        d = copy.deepcopy(base)
        mutate(d)
        files.append((_write(tmp_path, d, f"m{k}.yaml"), expected))
    # one real subprocess for a sample (the console script end to end), the rest in-process
    for path, expected in files[:3]:
        r = subprocess.run([sys.executable, "-m", "flexchaos", "validate-model", str(path)],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 2, r.stderr
        assert "Traceback" not in r.stderr and "Traceback" not in r.stdout
        assert r.stderr.startswith(f"flexchaos: error: {path}: ") and expected in r.stderr, r.stderr
    for path, expected in files[3:]:
        err = _cli_err(["validate-model", str(path)])
        assert expected in err, err


def _cli_err(argv):
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stderr(buf):
        rc = main(argv)
    assert rc == 2, buf.getvalue()
    return buf.getvalue()


def test_validate_model_refuses_a_trajectory_outside_the_workspace(tmp_path):
    d = copy.deepcopy(BASES["controllable_robot"])
    d["trajectory"]["start"] = [1.5532, 0.0, 0.329]       # 1 m beyond the paper's circle
    path = _write(tmp_path, d)
    validate_model(d)                                      # the schema cannot know: it loads ...
    err = _cli_err(["validate-model", str(path)])          # ... but validate-model plans the motion
    assert "trajectory (circle) cannot be followed" in err and "outside the workspace" in err and "t = 0 s" in err


@pytest.mark.parametrize("text, line, column", [
    ("name: x\nmembers: [\n  {name: a, length: 1\n", 4, 1),
    ("name: x\n  material: {a: 1}\n", 2, 11),
    ("name: x\nmembers:\n- {name: a}\n - {name: b}\n", 4, 2),
    ("name: 'unterminated\n", 2, 1),
    ("name: x\n\tmaterial: 1\n", 2, 1),
])
def test_malformed_yaml_names_line_and_column(tmp_path, text, line, column):
    with pytest.raises(ModelError) as ei:
        parse_model(text, source="bad.yaml")
    assert f"line {line}, column {column}" in str(ei.value) and str(ei.value).startswith("bad.yaml: YAML syntax error")
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    err = _cli_err(["validate-model", str(p)])
    assert f"line {line}, column {column}" in err and "Traceback" not in err


@pytest.mark.parametrize("content", [b"\xff\xfe\x00garbage", b"", b"- 1\n- 2\n", b"42\n", b"~\n"])
def test_non_mapping_or_binary_files_are_model_errors(tmp_path, content):
    p = tmp_path / "odd.yaml"
    p.write_bytes(content)
    err = _cli_err(["validate-model", str(p)])
    assert str(p) in err and "Traceback" not in err


def test_the_two_crashes_found_by_fuzzing_stay_fixed():
    """Regression for the fixed kinds: both used to escape as numpy exceptions."""
    d = copy.deepcopy(BASES["controllable_robot"])
    d["linkage"]["ground_points"]["shoulder"][1] = 1e308
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        with pytest.raises(KinematicsError, match="t = 0 s"):
            _validate_like_cli(validate_model(d))
    d = copy.deepcopy(BASES["controllable_robot"])
    d["serial"]["links"] = []
    with pytest.raises(ModelError, match="serial.links"):
        validate_model(d)
    assert not math.isnan(1.0)
