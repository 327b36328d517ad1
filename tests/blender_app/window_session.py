"""A session in a real Blender window (under Xvfb), driven by a timer.

    blender -noaudio --factory-startup --python tests/blender_app/window_session.py -- RESULTS.json

Run by tests/blender_app/test_window.py, which reads RESULTS.json and decides;
this script only does and measures (tools/blender_window.py: ticks, redraws,
counted callbacks, every error raised in a timer or draw handler). Evolve is
started from its operator and runs while the event loop turns; Cancel; the
run's end bakes; the Muscle Analysis panel, the viewport chart and the overlay
draw; a via point moved updates the panel.
"""

import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(REPO_ROOT), str(REPO_ROOT / "tests" / "blender")]

import bpy  # noqa: E402
from blender_harness import tiny_budget  # noqa: E402

from tools import blender_window  # noqa: E402

ENDLESS_GENERATIONS = 100_000
GENERATIONS = 8  # enough pumps to see progress step by step on a loaded machine


def key_count(obj):
    """Keyframes of obj's first F-curve, on a plain (before 4.4) or slotted action."""
    if obj.animation_data is None or obj.animation_data.action is None:
        return 0
    action = obj.animation_data.action
    if not hasattr(action, "slots"):
        curves = action.fcurves
    else:
        curves = action.layers[0].strips[0].channelbag(obj.animation_data.action_slot).fcurves
    return len(curves[0].keyframe_points) if len(curves) else 0


def counted_callbacks(driver):
    """Wrap the add-on's draw handlers, its session timer, its analysis timer
    and the Muscle Analysis panel's draw, to count their calls."""
    overlay = blender_window.submodule("panels.overlay")
    analysis = blender_window.submodule("panels.analysis")
    session = blender_window.submodule("operators.session")
    for name, drawing in (("overlay draw", overlay._drawing), ("chart draw", analysis._chart)):
        drawing.remove()
        drawing.callback = driver.count(name, drawing.callback)
        drawing.add()
    # both timers are registered by the module's global name when needed
    session.timer_pump = driver.count("session timer", session.timer_pump)
    analysis._timer = driver.count("analysis timer", analysis._timer)
    driver.count_draw("analysis panel draw", analysis.FROG_PT_muscle_analysis)
    evolution_panel = blender_window.submodule("panels.evolution").FROG_PT_evolution
    driver.count_draw("evolution panel draw", evolution_panel)
    return session, analysis


def script(driver, folder):
    blender_window.enable_installed()
    session, analysis = counted_callbacks(driver)
    sessions = session.SESSIONS
    yield
    with driver.override():
        bpy.ops.object.select_all(action="SELECT")
        bpy.ops.object.delete()
        assert bpy.ops.frog.create_paper_frog() == {"FINISHED"}
    yield from driver.sidebar("Frog")
    scene = bpy.context.scene
    tiny_budget(scene, GENERATIONS, preview_every=1)
    bpy.ops.wm.save_as_mainfile(filepath=str(folder / "window.blend"))
    yield from driver.wait_redraws()

    # Evolve from its operator: it returns at once; the event loop goes on
    with driver.override():
        assert bpy.ops.frog.evolve_start(name="window") == {"FINISHED"}
    progress = bpy.context.window_manager.frog_progress
    driver.record("running after start", sessions.running())
    ticks, redraws = driver.ticks, driver.redraws
    panel_draws = driver.counts["evolution panel draw"]
    generations_seen, preview_keys = set(), 0
    torso = scene.objects["torso"]

    def watch():
        nonlocal preview_keys
        if progress.state == "running":
            generations_seen.add(progress.generation)
            preview_keys = max(preview_keys, key_count(torso))
        return not sessions.running()

    yield from driver.wait_until(watch, "the evolution's end")
    driver.record("ticks while evolving", driver.ticks - ticks)
    driver.record("redraws while evolving", driver.redraws - redraws)
    driver.record("evolution panel draws while evolving",
                  driver.counts["evolution panel draw"] - panel_draws)
    driver.record("generations seen while running", sorted(generations_seen))
    driver.record("preview keys while running", preview_keys)
    driver.record("longest UI stall (ms), as the add-on measured it", progress.longest_stall_ms)
    driver.record("state at the end", progress.state)
    driver.record("generation at the end", progress.generation)
    driver.record("torso keys at the end", key_count(torso))
    driver.record("frames in the scene", scene.frame_end - scene.frame_start + 1)

    # Cancel a run that would not end by itself
    scene.frog_jump.evolution.generations = ENDLESS_GENERATIONS
    with driver.override():
        assert bpy.ops.frog.evolve_start(name="cancelled") == {"FINISHED"}
    yield from driver.wait_until(lambda: progress.generation >= 1, "a generation to cancel")
    running = sessions.active
    with driver.override():
        assert bpy.ops.frog.evolve_cancel() == {"FINISHED"}
    yield from driver.wait_ticks(3)
    driver.record("state after cancel", progress.state)
    driver.record("resumable after cancel", progress.resumable)
    driver.record("thread alive after cancel", running.run.poll().state == "running")
    driver.record("session after cancel", sessions.active is not None)

    # The Muscle Analysis panel for a joint: the panel asks, its timer recomputes
    knee = scene.objects["knee.L"]
    for obj in bpy.context.selected_objects:
        obj.select_set(False)
    knee.select_set(True)
    bpy.context.view_layer.objects.active = knee
    yield from driver.sidebar("Frog")
    yield from driver.wait_until(lambda: analysis.LIVE.target == "knee.L" and analysis.LIVE.curves,
                                 "the analysis of knee.L")
    chart_calls = driver.counts["chart draw"]
    yield from driver.wait_redraws(3)
    driver.record("chart draws with curves", driver.counts["chart draw"] - chart_calls)
    rows = analysis.panel_rows(analysis.LIVE)

    def arm_of(rows, muscle):
        return next(m["moment_arm_mm"] for row in rows for m in row["muscles"]
                    if m["muscle"] == muscle)

    before = arm_of(rows, "knee_extensor.L")
    recomputes = analysis.LIVE.recomputes
    # move the knee extensor's via point 3 mm away from the knee's axis
    via = scene.objects["knee_extensor.L:p1"]
    via.location.z += 0.003
    yield from driver.wait_until(lambda: analysis.LIVE.recomputes > recomputes,
                                 "a recompute after moving the via point")
    yield from driver.wait_redraws(2)
    after = arm_of(analysis.panel_rows(analysis.LIVE), "knee_extensor.L")
    driver.record("moment arm before and after the move (mm)", [before, after])
    driver.record("analysis panel draws", driver.counts["analysis panel draw"])


def main():
    (results,) = blender_window.script_arguments()
    results = Path(results).resolve()
    driver = blender_window.WindowDriver(results)
    driver.run(script(driver, results.parent))


main()
