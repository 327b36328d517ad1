"""The hypothesis tests' variants of paper-v1 (lab/variants.py) and
lab/ablations.py, which evolves them."""

import dataclasses
import json

from frog_addon.experiment.compare import finished_run
from frog_addon.model import presets
from frog_addon.model.spec import spec_to_dict
from frog_addon.sim import mjcf
from lab import ablations as tool
from lab.variants import variant


def test_the_knee_lever_variant_has_the_shipped_frogs_muscles():
    assert variant("knee-lever").muscles == presets.paper_frog().muscles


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
