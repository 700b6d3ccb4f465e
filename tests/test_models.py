"""The neutral model format: loading, validation messages, schema export."""

import json

import pytest
import yaml

from flexchaos.cli import main
from flexchaos.errors import ModelError
from flexchaos.models import bundled_models, json_schema, load_model, parse_model
from flexchaos.models.loader import BUNDLED_DIR


def robot_data():
    return yaml.safe_load((BUNDLED_DIR / "controllable_robot.yaml").read_text())


def errors_of(data):
    with pytest.raises(ModelError) as exc:
        parse_model(yaml.safe_dump(data), source="bad.yaml")
    return str(exc.value)


def test_bundled_models_load():
    assert {"controllable_robot", "cantilever"} <= set(bundled_models())
    m = load_model()
    assert m.name == "controllable_robot"
    assert sum(x.elements for x in m.members) == 11          # the paper's 11 elements
    assert len(m.serial.dh) == 6
    assert m.test_pose.measured_hz == 6.836 and m.test_pose.computed_hz == 6.84
    assert m.trajectory.radius == 0.05
    # areas from masses: A = m / (rho L)
    rear = m.member("rear_arm")
    assert m.area(rear) == pytest.approx(12.68 / (7850 * 0.6))


def test_bell_crank_split_keeps_table2_mass():
    m = load_model()
    assert m.member("rotating_arm").mass + m.member("elbow_arm").mass == pytest.approx(4.274, abs=1e-4)


def test_every_assumed_number_has_a_reason():
    """Each line of the model file that sets a number either says 'paper' or carries a comment (a
    reference's tolerance carries its reason in its own ``reason`` field)."""
    text = (BUNDLED_DIR / "controllable_robot.yaml").read_text().splitlines()
    for i, line in enumerate(text, 1):
        body = line.split("#")[0]
        if any(ch.isdigit() for ch in body) and ":" in body and not body.strip().startswith("-"):
            key = body.split(":")[0].strip()
            if key in ("name",):
                continue
            block = "\n".join(text[max(0, i - 3):i])
            assert "#" in line or "#" in block or "reason: " in body, f"line {i} sets a number without a reason: {line!r}"


def test_hash_is_stable_and_content_based():
    a, b = load_model(), load_model()
    assert a.hash == b.hash and len(a.hash) == 16
    c = a.with_updates(gravity=[0.0, 0.0, -9.8])
    assert c.hash != a.hash


def test_negative_length_names_path_and_value():
    d = robot_data()
    d["members"][3]["length"] = -0.6
    msg = errors_of(d)
    assert msg == "bad.yaml: members[3].length: must be > 0, got -0.6"


def test_unknown_key_rejected_by_name():
    d = robot_data()
    d["members"][0]["lenght"] = 0.2
    assert "members[0]: unknown key 'lenght'" in errors_of(d)
    d = robot_data()
    d["colour"] = "red"
    assert "unknown key 'colour'" in errors_of(d)


def test_missing_key_and_wrong_type():
    d = robot_data()
    del d["material"]["density"]
    assert "material.density: required field missing" in errors_of(d)
    d = robot_data()
    d["material"]["youngs_modulus"] = "steel"
    assert "material.youngs_modulus: must be a number, got 'steel'" in errors_of(d)


def test_nan_and_inf_rejected():
    d = robot_data()
    d["members"][1]["mass"] = float("nan")
    assert "members[1].mass" in errors_of(d)
    d = robot_data()
    d["gravity"] = [0, 0, float("inf")]
    assert "gravity[2]: must be a finite number" in errors_of(d)


def test_joint_referencing_missing_member():
    d = robot_data()
    d["linkage"]["joints"][3]["b"] = "pull_rod2.start"
    msg = errors_of(d)
    assert "linkage.joints[3].b: unknown member 'pull_rod2'" in msg


def test_disconnected_linkage():
    d = robot_data()
    d["members"].append({"name": "loose", "length": 0.1, "mass": 0.1})
    assert "not connected to the ground" in errors_of(d)


def test_bad_point_reference_and_pose_length():
    d = robot_data()
    d["linkage"]["joints"][3]["a"] = "left_crank@1.5"
    assert "linkage.joints[3].a" in errors_of(d)
    d = robot_data()
    d["test_pose"]["pose"]["theta"] = [0.0, 1.0]
    assert "test_pose.pose.theta: needs 5 or 6 joint angles, got 2" in errors_of(d)


def test_yaml_syntax_error_has_line_and_column():
    with pytest.raises(ModelError) as exc:
        parse_model("name: x\nmembers: [a, b\nmaterial: {}\n", source="broken.yaml")
    assert "broken.yaml: YAML syntax error at line" in str(exc.value)
    assert "column" in str(exc.value)


def test_json_schema_export():
    s = json_schema()
    assert s["title"] == "flexchaos robot model"
    assert "members" in s["properties"] and s["additionalProperties"] is False
    json.dumps(s)


def test_validate_model_cli(tmp_path, capsys):
    assert main(["validate-model", "controllable_robot"]) == 0
    assert "valid model 'controllable_robot'" in capsys.readouterr().out
    d = robot_data()
    d["members"][3]["length"] = -0.6
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(d))
    assert main(["validate-model", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "members[3].length: must be > 0, got -0.6" in err and "Traceback" not in err
    assert main(["validate-model", str(tmp_path / "nope.yaml")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_validate_model_subprocess_no_traceback(tmp_path):
    import subprocess
    import sys
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    r = subprocess.run([sys.executable, "-m", "flexchaos", "validate-model", str(bad)], capture_output=True, text=True)
    assert r.returncode == 2
    assert "YAML syntax error at line 2, column 1" in r.stderr and "Traceback" not in r.stderr
