"""Drive a real Blender window from a script: steps run by a persistent timer.

Runs inside the Blender program (``blender --python SCRIPT``, with a display),
not in the bpy module. A script is a generator of steps; each ``yield`` hands
the event loop back for one timer tick, so windows redraw, the add-on's timers
fire and its draw handlers are called between two steps::

    driver = WindowDriver(results_path)
    driver.run(my_script(driver))      # def my_script(driver): ... yield ...

``driver.wait_until(condition, what)`` yields until ``condition()`` is true,
failing after MAX_WAIT_TICKS ticks (ticks, not seconds). ``driver.count(name,
function)`` wraps a timer or draw callback to count its calls; every error
raised in a timer, a draw handler or a panel's draw (Blender prints them and
goes on) is caught by ``sys.excepthook`` and recorded, as is an error of the
script itself. At the end the results (ticks, redraws, counts, the script's
``driver.record(...)`` values and the errors) are written as JSON and Blender
quits: its exit status cannot tell of an error raised in a timer.
"""

import json
import subprocess
import sys
import traceback
from pathlib import Path

import bpy

TICK_S = 0.01
MAX_WAIT_TICKS = 200_000  # a hang guard far above any step here, not a timing


class WindowDriver:
    def __init__(self, results_path):
        self.results_path = Path(results_path)
        self.ticks = 0
        self.redraws = 0
        self.counts = {}
        self.values = {}
        self.errors = []
        self.finished = False
        self.script = None
        sys.excepthook = self.excepthook
        # --factory-startup shows the splash over the view after this script starts
        bpy.context.preferences.view.show_splash = False
        self.handle = bpy.types.SpaceView3D.draw_handler_add(
            self.count_redraw, (), "WINDOW", "POST_PIXEL")

    def excepthook(self, kind, value, tb):
        self.errors.append("".join(traceback.format_exception(kind, value, tb)))
        sys.__excepthook__(kind, value, tb)

    def count_redraw(self):
        self.redraws += 1

    def count(self, name, function):
        """`function`, counting its calls under `name` (errors it raises are
        recorded by the excepthook when Blender prints them)."""
        self.counts.setdefault(name, 0)

        def counted(*args, **kwargs):
            self.counts[name] += 1
            return function(*args, **kwargs)

        counted.__wrapped__ = function
        return counted

    def count_draw(self, name, panel):
        """Count the calls of `panel`'s draw. Blender passes a method as many
        arguments as its code names, so the wrapper names them."""
        self.counts.setdefault(name, 0)
        draw = panel.draw

        def counted(panel_self, context):
            self.counts[name] += 1
            return draw(panel_self, context)

        panel.draw = counted

    def record(self, name, value):
        self.values[name] = value

    # --- context for operators and views ------------------------------------

    def window(self):
        return bpy.context.window_manager.windows[0]

    def view3d(self):
        """(area, window region, space) of the largest 3D View."""
        areas = [a for a in self.window().screen.areas if a.type == "VIEW_3D"]
        area = max(areas, key=lambda a: a.width * a.height)
        region = next(r for r in area.regions if r.type == "WINDOW")
        return area, region, area.spaces.active

    def override(self):
        area, region, _space = self.view3d()
        return bpy.context.temp_override(window=self.window(), area=area, region=region)

    def sidebar(self, category="Frog"):
        """Show the 3D View's sidebar at its tab `category` (a step: ``yield
        from``). Before Blender 4.5 the tab cannot be set from Python: the
        tab strip is clicked (xdotool) from the top down until it shows."""
        area, _region, space = self.view3d()
        space.show_region_ui = True
        yield from self.wait_redraws(2)
        ui = next(r for r in area.regions if r.type == "UI")
        if ui.active_panel_category == category:
            return
        try:
            ui.active_panel_category = category
        except AttributeError:  # read-only before 4.5
            yield from self.click_tab(ui, category)
        yield from self.wait_redraws(2)
        if ui.active_panel_category != category:
            raise AssertionError(f"the sidebar shows {ui.active_panel_category!r},"
                                 f" not {category!r}")

    def click_tab(self, ui, category):
        window = self.window()
        x_window = self.x_window()
        x = ui.x + ui.width - 8  # the tab strip, at the sidebar's outer edge
        top = window.height - (ui.y + ui.height)  # X counts from the top, Blender the bottom
        for y in range(top + 8, top + ui.height - 8, 10):
            subprocess.run(["xdotool", "mousemove", "--window", x_window, str(x), str(y),
                            "click", "1"], check=True)
            yield from self.wait_redraws(1)
            if ui.active_panel_category == category:
                return

    def screenshot(self, path, area=None):
        """The window as the X screen shows it now, as PNG, cropped to `area`
        if given (Blender's own screenshot is black under Xvfb)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        crop = "cat"
        if area is not None:  # X counts from the top, Blender from the bottom
            top = self.window().height - (area.y + area.height)
            crop = (f"pamcut -left {area.x} -top {top} -width {area.width}"
                    f" -height {area.height}")
        window = self.x_window()
        with path.open("wb") as out:
            subprocess.run(f"xwd -id {window} -silent | xwdtopnm 2>/dev/null | {crop}"
                           " | pnmtopng 2>/dev/null", shell=True, check=True, stdout=out)

    def x_window(self):
        """The X window id of Blender's window."""
        found = subprocess.run(["xdotool", "search", "--onlyvisible", "--class", "blender"],
                               capture_output=True, text=True, check=True).stdout.split()
        return found[0]

    # --- the loop ---------------------------------------------------------------

    def wait_until(self, condition, what):
        print(f"blender_window: tick {self.ticks}: waiting for {what}", flush=True)
        for _ in range(MAX_WAIT_TICKS):
            if self.errors:  # a timer that raised is not called again: stop now
                raise AssertionError(f"an error was raised while waiting for {what}")
            if condition():
                return
            yield
        raise AssertionError(f"still waiting for {what} after {MAX_WAIT_TICKS} ticks")

    def wait_ticks(self, n):
        for _ in range(n):
            yield

    def wait_redraws(self, n=2):
        """Until the 3D View has drawn `n` more times (what a screenshot needs)."""
        area, _region, _space = self.view3d()
        area.tag_redraw()
        target = self.redraws + n
        yield from self.wait_until(lambda: self.redraws >= target, f"{n} redraws")

    def run(self, script):
        self.script = script
        bpy.app.timers.register(self.tick, first_interval=TICK_S, persistent=True)

    def tick(self):
        if self.finished:
            return None
        self.ticks += 1
        try:
            next(self.script)
        except StopIteration:
            self.finish()
            return None
        except Exception:
            self.errors.append("the script: " + traceback.format_exc())
            traceback.print_exc()
            self.finish()
            return None
        return TICK_S

    def finish(self):
        self.finished = True
        bpy.types.SpaceView3D.draw_handler_remove(self.handle, "WINDOW")
        document = {"ticks": self.ticks, "redraws": self.redraws, "counts": self.counts,
                    "values": self.values, "errors": self.errors,
                    "blender": bpy.app.version_string}
        self.results_path.parent.mkdir(parents=True, exist_ok=True)
        self.results_path.write_text(json.dumps(document, indent=1) + "\n")
        print(f"blender_window: results in {self.results_path}", flush=True)
        with bpy.context.temp_override(window=self.window()):
            bpy.ops.wm.quit_blender()


def script_arguments():
    """The arguments after ``--`` on Blender's command line."""
    return sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []


def enable_installed(module="bl_ext.user_default.frog_jump"):
    import addon_utils

    enabled = addon_utils.enable(module, default_set=True, handle_error=None)
    if enabled is None:
        raise RuntimeError(f"{module} did not enable")
    return enabled


def submodule(name, package="bl_ext.user_default.frog_jump"):
    full = f"{package}.{name}"
    __import__(full)
    return sys.modules[full]
