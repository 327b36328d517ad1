"""The installed extension in a real Blender window with its event loop
(Blender 4.3 under Xvfb, in the root `make blender-app` builds).

tests/blender_app/window_session.py drives the session with a timer and
writes what it saw as JSON; this test reads it and decides. Blender's exit
status is not enough: an error raised in a timer or a draw handler is printed
and Blender goes on, so the session records each one (sys.excepthook) and any
fails the test. Needs root, the Blender root, the extension zip and
.blender-site/app: `make test-blender-app` makes them first.
"""

import json
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
HANG_GUARD_S = 900  # only ends a hung Blender; nothing is decided by time


@pytest.fixture(scope="module")
def session():
    base = REPO_ROOT / "out" / "blender-app"
    base.mkdir(parents=True, exist_ok=True)
    folder = Path(tempfile.mkdtemp(prefix="window-", dir=base))
    results = folder / "results.json"
    inside = f"/frog/{results.relative_to(REPO_ROOT)}"
    command = ["bash", "tools/blender_app.sh", "exec", "bash", "tools/blender_user.sh", "--xvfb",
               "blender", "-noaudio", "--factory-startup", "--python",
               "tests/blender_app/window_session.py", "--", inside]
    done = subprocess.run(command, cwd=REPO_ROOT, capture_output=True, text=True,
                          timeout=HANG_GUARD_S)
    log = done.stdout[-6000:] + done.stderr[-6000:]
    try:
        assert done.returncode == 0, log
        assert results.exists(), f"the session wrote no results\n{log}"
        yield json.loads(results.read_text()), log
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def test_no_error_in_any_timer_draw_handler_or_panel(session):
    results, log = session
    assert results["errors"] == [], "\n".join(results["errors"])
    assert results["blender"].startswith("4.3"), results["blender"]


def test_evolve_runs_in_the_background_while_the_event_loop_turns(session):
    results, _log = session
    values, counts = results["values"], results["counts"]
    assert values["running after start"] is True  # the operator returned at once
    # the loop turned and the view redrew while the run went on (how often
    # depends on the machine's load: a few times is the claim)
    assert values["ticks while evolving"] >= 2, values
    assert values["redraws while evolving"] >= 2, values
    assert values["evolution panel draws while evolving"] >= 2, values
    assert counts["session timer"] >= 2, counts
    # progress was shown generation by generation, previews baked on the way
    assert len(values["generations seen while running"]) >= 2, values
    assert values["preview keys while running"] > 0, values


def test_the_runs_end_bakes_the_best(session):
    values = session[0]["values"]
    assert values["state at the end"] == "finished"
    assert values["generation at the end"] == 8
    assert values["torso keys at the end"] == values["frames in the scene"] == 31


def test_cancel_stops_the_run_and_leaves_it_resumable(session):
    values = session[0]["values"]
    assert values["state after cancel"] == "cancelled"
    assert values["resumable after cancel"] is True
    assert values["thread alive after cancel"] is False
    assert values["session after cancel"] is False


def test_muscle_analysis_panel_chart_and_overlay_draw_and_follow_a_moved_via_point(session):
    values, counts = session[0]["values"], session[0]["counts"]
    assert counts["overlay draw"] >= 3, counts
    assert counts["analysis panel draw"] > 0, counts
    assert counts["analysis timer"] >= 2, counts  # the first analysis and after the move
    assert values["chart draws with curves"] >= 3, values
    before, after = values["moment arm before and after the move (mm)"]
    assert abs(after - before) > 0.1, (before, after)
