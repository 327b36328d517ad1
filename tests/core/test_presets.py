"""The named presets: the shipped frog ("paper"), the first model
("paper-v1") and its hypothesis-test variants (docs/model.md), and
lab/ablations.py, which evolves the variants."""

import dataclasses
import json

import pytest

from frog_addon.cli.main import main
from frog_addon.experiment.compare import finished_run
from frog_addon.model import presets
from frog_addon.model.spec import spec_to_dict
from frog_addon.sim import mjcf, variants
from lab import ablations as tool
from lab.variants import variant


def knee_arms_mm(spec):
    compiled = mjcf.build_model(spec, "muscle")
    data = mjcf.initial_data(compiled)
    arms = mjcf.tendon_jacobian(compiled.model, data)
    dof = compiled.model.joint("knee.L").dofadr[0]
    return {
        m: 1000 * arms[compiled.model.tendon(m).id, dof]
        for m in ("knee_extensor.L", "knee_flexor.L")
    }


def differences(a, b, path=""):
    """The paths at which two JSON-like documents differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        return [p for key in a.keys() | b.keys()
                for p in differences(a.get(key), b.get(key), f"{path}.{key}")]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [p for i, (x, y) in enumerate(zip(a, b, strict=True))
                for p in differences(x, y, f"{path}[{i}]")]
    return [] if a == b else [path]


@pytest.mark.parametrize("mode", ["muscle", "skeleton"])
def test_paper_differs_from_paper_v1_in_what_docs_model_md_lists(mode):
    new = spec_to_dict(variants.preset("paper", mode))["spec"]
    old = spec_to_dict(variants.preset("paper-v1", mode))["spec"]
    knee_extensors = [i for i, m in enumerate(old["muscles"]) if m["name"] in
                      presets.KNEE_EXTENSORS]
    # a point's coordinates count as one difference
    changed = sorted({path.split(".position_m")[0] for path in differences(new, old)})
    expected = sorted(
        [".name", ".servo_limit"]
        + [f".muscles[{i}].{field}" for i in knee_extensors
           for field in ("elastic_k_per_m", "viscous_b_s_per_m")]
        + [f".muscles[{i}].path[2]" for i in knee_extensors]  # the insertion
    )
    assert changed == expected
    assert (new["name"], new["servo_limit"]) == ("paper_frog_v2", "muscle-envelope")
    assert (old["name"], old["servo_limit"]) == ("paper_frog", "constant")


def test_the_longer_knee_lever_lengthens_only_the_knee_extensors_arm():
    before, after = knee_arms_mm(presets.paper_frog_v1()), knee_arms_mm(presets.paper_frog())
    assert before["knee_extensor.L"] == pytest.approx(2.88, abs=0.01)
    assert after["knee_extensor.L"] == pytest.approx(4.33, abs=0.01)
    assert after["knee_flexor.L"] == pytest.approx(before["knee_flexor.L"], abs=1e-9)
    assert variant("knee-lever").muscles == presets.paper_frog().muscles


def test_the_servo_limit_changes_nothing_in_muscle_mode():
    constant = presets.paper_frog()
    constant.servo_limit = "constant"
    assert mjcf.build_model(constant).xml == mjcf.build_model(presets.paper_frog()).xml


def test_servo_speed_damps_every_hinge_a_muscle_crosses():
    spec = variant("servo-speed", "skeleton")
    v1 = {joint.name: joint for joint in presets.paper_frog_v1().joints}
    for joint in spec.joints:
        added = joint.damping_nms_per_rad - v1[joint.name].damping_nms_per_rad
        if joint.name.startswith("wrist"):
            assert added == 0.0  # no muscle crosses the wrist
        else:
            assert added > 0.0, joint.name
        assert dataclasses.replace(joint, damping_nms_per_rad=0.0) == dataclasses.replace(
            v1[joint.name], damping_nms_per_rad=0.0
        )
    mjcf.build_model(spec)


def test_both_changes_damp_the_knee_by_the_longer_levers_slope_too():
    def knee_damping(name):
        spec = variant(name, "skeleton")
        return next(j.damping_nms_per_rad for j in spec.joints if j.name == "knee.L")

    assert knee_damping("knee-lever-servo-speed") > knee_damping("servo-speed")


def test_an_unknown_preset_is_refused_with_the_known_ones():
    with pytest.raises(ValueError, match="paper-v1"):
        variants.preset("paper-v3")


@pytest.mark.parametrize("name", ["paper", "paper-v1"])
def test_cli_writes_the_preset_by_name(tmp_path, name):
    out = tmp_path / "frog.json"
    assert main(["spec", "--preset", name, "-o", str(out)]) == 0
    assert json.loads(out.read_text()) == spec_to_dict(variants.preset(name))


def test_ablations_tool_evolves_a_variant_in_a_run_folder_of_its_preset(tmp_path, capsys):
    assert tool.main(["knee-lever", "--seeds", "3", "--generations", "1", "--out",
                      str(tmp_path)]) == 0
    folder = tmp_path / "muscle-knee-lever-seed3"
    saved = json.loads((folder / "spec.json").read_text())
    assert saved == spec_to_dict(variant("knee-lever"))
    row, _ = finished_run(folder)
    assert (row.mode, row.seed, row.generations) == ("muscle", 3, 1)
    table = (tmp_path / "table-knee-lever.md").read_text()
    assert f"{row.cumulative_distance_m:.3f}" in table
    # rerunning resumes the finished run instead of starting again
    assert tool.main(["knee-lever", "--seeds", "3", "--generations", "1", "--out",
                      str(tmp_path)]) == 0
    assert finished_run(folder)[0] == row
