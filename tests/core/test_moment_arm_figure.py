"""The CLI's moment-arm figure draws what the Blender panel draws, in its
colours (model.colours), with the strength curves in the legend, both axes'
zeros level, equal curves told apart, and a note where no muscle crosses."""

import dataclasses

import numpy as np
import pytest
from matplotlib.colors import to_rgba

from frog_addon.cli.analysis import figure
from frog_addon.experiment.plots import import_pyplot
from frog_addon.model.colours import EXTENSOR, FLEXOR
from frog_addon.model.presets import paper_frog
from frog_addon.sim.analysis import analyse


@pytest.fixture(scope="module")
def pyplot():
    return import_pyplot()


def marker_lines(axis):
    return [line for line in axis.get_lines() if line.get_linestyle() == "None"]


def test_colours_follow_the_panel_and_the_legend_names_the_strength_curves(pyplot):
    analysis = analyse(paper_frog(), ["knee.L"])
    (curves,) = analysis.joints
    drawn = figure(analysis, pyplot)
    axis, torque = drawn.axes[0], drawn.axes[1]
    by_label = {line.get_label(): line for line in marker_lines(axis)}
    for muscle in curves.muscles:
        action = curves.action(muscle)
        line = by_label[f"{muscle} ({action})"]
        expected = EXTENSOR if action == "extensor" else FLEXOR
        assert to_rgba(line.get_color()) == pytest.approx(expected)
    assert {curves.action(m) for m in curves.muscles} == {"extensor", "flexor"}
    labels = [text.get_text() for text in axis.get_legend().get_texts()]
    assert "most extending torque (N m)" in labels and "most flexing torque (N m)" in labels
    dashed = {line.get_label(): line for line in torque.get_lines()}
    assert to_rgba(dashed["most extending torque (N m)"].get_color()) == pytest.approx(EXTENSOR)
    # both zeros at the same height
    drawn.canvas.draw()
    left_zero = axis.transData.transform((0.0, 0.0))[1]
    right_zero = torque.transData.transform((0.0, 0.0))[1]
    assert left_zero == pytest.approx(right_zero, abs=0.5)
    pyplot.close(drawn)


def test_identical_curves_stay_visible_and_a_joint_without_muscles_says_so(pyplot):
    spec = paper_frog()
    twin = dataclasses.replace(spec.muscle("knee_extensor.L"), name="knee_extensor_twin.L")
    spec.muscles.append(twin)
    spec.muscles.append(dataclasses.replace(spec.muscle("knee_extensor.R"),
                                            name="knee_extensor_twin.R"))
    analysis = analyse(spec, ["knee.L", "wrist.L"])
    knee, wrist = analysis.joints
    assert len(wrist.muscles) == 0
    rows = [knee.muscles.index(m) for m in ("knee_extensor.L", "knee_extensor_twin.L")]
    assert np.array_equal(*knee.moment_arms_m[rows])  # the same curve twice
    drawn = figure(analysis, pyplot)
    lines = {line.get_label(): line for line in marker_lines(drawn.axes[0])}
    one, other = lines["knee_extensor.L (extensor)"], lines["knee_extensor_twin.L (extensor)"]
    # told apart by their markers, placed at different angles
    assert one.get_marker() != other.get_marker()
    assert not np.array_equal(one.get_xdata(), other.get_xdata())
    wrist_axis = next(a for a in drawn.axes if a.get_title() == "wrist.L")
    assert any("no muscle crosses this joint" in t.get_text() for t in wrist_axis.texts)
    pyplot.close(drawn)
