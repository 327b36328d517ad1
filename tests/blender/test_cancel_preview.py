"""Cancel while a generation that asks for a preview is still undrained."""

import bpy
from blender_harness import tiny_frog

from tools.checkout import load_addon


def test_cancel_with_a_preview_due_in_the_undrained_events(addon, tmp_path):
    # preview_every=1: every generation's event asks for one
    tiny_frog(tmp_path, generations=100_000, preview_every=1)
    sessions = load_addon().operators.session.SESSIONS
    assert bpy.ops.frog.evolve_start(name="due", wait=False) == {"FINISHED"}
    try:
        run = sessions.active.run
        # not pumped: wait on the queue itself for generation 1's event, and
        # leave it there for the cancel's last drain
        while True:
            event = run.events.get()
            if event.kind == "generation" and event.generation >= 1:
                run.events.put(event)
                break
        assert bpy.ops.frog.evolve_cancel() == {"FINISHED"}
    finally:
        sessions.stop()
    progress = bpy.context.window_manager.frog_progress
    assert progress.state == "cancelled" and progress.resumable
