"""The evolution session: a run in its worker thread and what the UI does with it.

``EvolutionSession`` drains the core's ``EvolutionRun`` events on the main
thread (worker threads never touch bpy), shows the progress
(``WindowManager.frog_progress``) and, every ``preview_every`` generations and
at the end, replays the best network so far in a helper thread and bakes it
on the main thread in slices, so the user can scrub it while evolution goes
on. In the interface a ``bpy.app.timers`` callback (``timer_pump``) pumps the
session; in background mode (``blender -b``, the bpy module) no timer fires
and ``frog.evolve_start`` pumps it in a loop (``pump_to_end``).

``SESSIONS`` holds the one evolution this Blender runs at a time.
Unregistering the add-on or loading another file cancels the run and joins
its thread (an ``atexit`` hook does the same when Blender quits).

Runs are kept next to the .blend (``<name>_frog_runs/``), or in the
extension's user folder for an unsaved file (``runs_root``).
"""

import atexit
import concurrent.futures
import math
import os
import time
from pathlib import Path

import bpy

from ..adapters import core_to_blender, stage
from . import app_handlers, undo

TIMER_INTERVAL_S = 0.05
BACKGROUND_POLL_S = 0.01
# Main-thread time one pump may spend baking a preview before it yields.
BAKE_SLICE_S = 0.01


def runs_root(context) -> Path:
    """Where this file's runs are kept."""
    if bpy.data.filepath:
        blend = Path(bpy.data.filepath)
        return blend.parent / f"{blend.stem}_frog_runs"
    package = __package__.rsplit(".", 1)[0]
    try:
        return Path(bpy.utils.extension_path_user(package, path="runs", create=True))
    except ValueError:  # loaded as a plain package, not as an installed extension
        return Path(bpy.utils.user_resource("SCRIPTS", path=os.path.join("frog_jump", "runs")))


def best_text(best_fitness, generation):
    """The best fitness in words: metres, or why there is none (nothing
    evaluated yet, or every simulation diverged: inf, never a score)."""
    if math.isfinite(best_fitness):
        return f"best {best_fitness:.2f} m (lower is better)"
    if generation == 0:
        return "no best yet"
    return "no best: every simulation diverged"


class EvolutionSession:
    """A run and what the UI does with it: drain its events, show progress,
    replay and bake previews. Everything but the run's own thread and the
    preview replays happens on the main thread, in `pump()`."""

    def __init__(self, run, scene_name, preview_every, fps_mode):
        self.run = run
        self.scene_name = scene_name
        self.preview_every = preview_every
        self.fps_mode = fps_mode
        self.previews = concurrent.futures.ThreadPoolExecutor(1, "frog preview")
        self.preview = None
        self.baking = None
        self.final_preview_wanted = False
        self.last_pump = None
        # how often pump() is meant to be called: its lateness is the stall
        self.interval_s = BACKGROUND_POLL_S if bpy.app.background else TIMER_INTERVAL_S
        self.longest_stall_s = 0.0
        self.done = False
        self.cancelled = False
        self.log = []
        # what the panel keeps showing about the previews (a too fast head)
        self.warning = ""

    def start(self):
        self.run.start()

    def pump(self, context=None):
        """Drain events, update the panel, bake finished previews. Returns
        True while there is more to do."""
        now = time.perf_counter()
        if self.last_pump is not None:
            late = now - self.last_pump - self.interval_s
            self.longest_stall_s = max(self.longest_stall_s, late)
        self.last_pump = now
        progress = bpy.context.window_manager.frog_progress
        finished_event = None
        while not self.run.events.empty():
            event = self.run.events.get_nowait()
            self.show(progress, event)
            if event.kind == "generation" and self.preview_every and (
                event.generation % self.preview_every == 0
            ):
                self.request_preview()
            if event.kind in ("finished", "cancelled", "failed"):
                finished_event = event
        self.longest_stall_s = max(self.longest_stall_s, time.perf_counter() - now)
        progress.longest_stall_ms = self.longest_stall_s * 1000.0
        if finished_event is not None:
            progress.resumable = finished_event.kind == "cancelled"
            unstable = self.run.unstable_message()
            if unstable is not None:  # nothing worth a preview
                progress.message = unstable
            elif finished_event.kind == "finished":
                self.final_preview_wanted = True
        if self.baking is not None:
            self.bake_slice()
        elif self.preview is not None and self.preview.done():
            self.start_baking()
        if self.final_preview_wanted and self.preview is None and self.baking is None:
            self.final_preview_wanted = False
            self.request_preview()
        running = self.run.poll().state == "running"
        self.done = (not running and self.preview is None and self.baking is None
                     and not self.final_preview_wanted)
        self.tag_redraw()
        return not self.done

    def show(self, progress, event):
        progress.state = event.kind if event.kind != "generation" else "running"
        progress.generation = event.generation
        progress.generations = event.generations
        progress.evaluations = event.evaluations
        progress.has_best = math.isfinite(event.best_fitness)
        if progress.has_best:
            progress.best_fitness = event.best_fitness
        if event.mean_fitness == event.mean_fitness:  # not NaN
            progress.mean_fitness = event.mean_fitness
        if event.evaluations_per_s == event.evaluations_per_s:
            progress.evaluations_per_s = event.evaluations_per_s
        if event.eta_s == event.eta_s:
            progress.eta_s = event.eta_s
        progress.diverged += event.n_diverged
        progress.message = event.message or self.warning
        line = (f"frog: generation {event.generation}/{event.generations},"
                f" {best_text(event.best_fitness, event.generation)}, {event.kind}")
        self.log.append(line)
        if bpy.app.background:
            print(line, flush=True)

    def request_preview(self):
        # after cancel() the preview pool is shut down: the events drained then
        # may still ask for a preview
        if self.cancelled or self.preview is not None or self.run.optimizer.generation == 0:
            return
        # a copy of the genome: the worker thread goes on changing ESP
        genome = self.run.best_genome.copy()
        run = self.run

        def replay_and_save():
            trajectory, _ = run.replay_best(genome)
            return trajectory

        self.preview = self.previews.submit(replay_and_save)

    def scene(self):
        """The run's scene: by its name, or, renamed since the run began, the
        scene whose run folder is this run's (the name is then followed);
        None where no scene is either (the message says so)."""
        scene = bpy.data.scenes.get(self.scene_name)
        if scene is not None:
            return scene
        for candidate in bpy.data.scenes:
            if self.is_its_scene(candidate):
                self.scene_name = candidate.name
                return candidate
        return None

    def is_its_scene(self, scene):
        chosen = scene.frog_jump.evolution.run_folder
        return bool(chosen) and os.path.realpath(bpy.path.abspath(chosen)) == os.path.realpath(
            self.run.folder)

    def start_baking(self):
        future, self.preview = self.preview, None
        progress = bpy.context.window_manager.frog_progress
        try:
            trajectory = future.result()
        except OSError as error:
            progress.message = f"preview not saved: {error}"
            return
        scene = self.scene()
        if scene is None:
            progress.message = (f"preview not baked: no scene holds this run any more (the"
                                f" scene {self.scene_name!r} was deleted, or its Run Folder"
                                f" changed); set a scene's Run Folder to {self.run.folder}")
            return
        from ..frog_addon.sim.metrics import implausible_speed_message

        too_fast = implausible_speed_message(trajectory, self.run.spec)
        if too_fast is not None:
            self.warning = progress.message = f"preview: {too_fast}"
        self.baking = Baking(trajectory, undo.data_block_counts())
        self.bake_slice()

    def bake_slice(self):
        """Bake objects of the preview until BAKE_SLICE_S has passed. The
        bake's generator holds the scene's objects: after an undo (which
        replaces them) it starts again on the new ones (`restart`)."""
        baking = self.baking
        scene = self.scene()
        if scene is None:
            self.baking = None
            return
        started = time.perf_counter()
        try:
            with bpy.context.temp_override(scene=scene):
                if baking.steps is None:
                    baking.steps = core_to_blender.bake_steps(
                        bpy.context, baking.trajectory, self.run.spec, self.fps_mode)
                next(baking.steps)  # at least one object a slice
                while time.perf_counter() - started < BAKE_SLICE_S:
                    next(baking.steps)
        except StopIteration:
            self.baking = None
            stage.ensure_camera(scene)  # the live scene renders with F12 too
            if undo.data_block_counts() != baking.counts:
                undo.push_step("Frog preview")
        except core_to_blender.BakeError as error:
            self.baking = None
            bpy.context.window_manager.frog_progress.message = f"preview not baked: {error}"

    def restart(self):
        """The scene's data was replaced (undo, redo): bake the preview again."""
        if self.baking is not None:
            self.baking.steps = None

    def cancel(self, wait=True):
        self.cancelled = True
        self.run.cancel()
        if wait:
            self.run.join()
        self.previews.shutdown(wait=wait)

    def tag_redraw(self):
        wm = bpy.context.window_manager
        for window in wm.windows:
            for area in window.screen.areas:
                if area.type == "VIEW_3D":
                    area.tag_redraw()


class Baking:
    """A preview being baked: its trajectory, the bake's generator (None:
    not started on the present objects) and the data-block counts before."""

    def __init__(self, trajectory, counts):
        self.trajectory = trajectory
        self.steps = None
        self.counts = counts


class Sessions:
    """The one evolution this Blender runs at a time."""

    def __init__(self):
        self.active = None

    def running(self):
        return self.active is not None and not self.active.done

    def stop(self, *_args):
        if self.active is not None:
            self.active.cancel(wait=True)
            self.active = None


SESSIONS = Sessions()


def timer_pump():
    session = SESSIONS.active
    if session is None:
        return None
    if session.pump():
        return TIMER_INTERVAL_S
    return None


def begin(context, run, preview_every, fps_mode):
    """Show `run` as starting in the panel, start its thread and make it the
    active session (in the interface, pumped by the timer from then on).
    Raises what run.start() raises when another process holds the run's
    folder (FolderBusyError) or went on with it (RunFolderError); the panel
    then shows the run as failed, with the message."""
    progress = context.window_manager.frog_progress
    progress.state, progress.diverged, progress.message = "running", 0, ""
    progress.best_fitness = run.best_fitness if math.isfinite(run.best_fitness) else 0.0
    progress.has_best = math.isfinite(run.best_fitness)
    progress.longest_stall_ms, progress.resumable = 0.0, False
    progress.generation = run.optimizer.generation
    progress.generations = run.settings.generations
    session = EvolutionSession(run, context.scene.name, preview_every, fps_mode)
    try:
        session.start()
    except Exception as error:
        progress.state, progress.message = "failed", str(error)
        raise
    SESSIONS.active = session
    return session


def pump_to_end(session):
    """Background mode, where no timer fires: pump `session` until the run
    and its last preview are over; the run's final status."""
    while session.pump():
        time.sleep(BACKGROUND_POLL_S)
    SESSIONS.active = None
    return session.run.poll()


def start_timer():
    bpy.app.timers.register(timer_pump, first_interval=TIMER_INTERVAL_S)


@bpy.app.handlers.persistent
def stop_before_loading(*_args):
    SESSIONS.stop()


@bpy.app.handlers.persistent
def restart_after_undo(*_args):
    if SESSIONS.active is not None:
        SESSIONS.active.restart()


HANDLERS = (
    (bpy.app.handlers.load_pre, stop_before_loading),
    (bpy.app.handlers.undo_post, restart_after_undo),
    (bpy.app.handlers.redo_post, restart_after_undo),
)


def register():
    app_handlers.add(HANDLERS)
    atexit.register(SESSIONS.stop)


def unregister():
    SESSIONS.stop()
    atexit.unregister(SESSIONS.stop)
    app_handlers.remove(HANDLERS)
    if bpy.app.timers.is_registered(timer_pump):
        bpy.app.timers.unregister(timer_pump)
