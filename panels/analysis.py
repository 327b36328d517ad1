"""The Muscle Analysis panel and its chart: what the active joint's muscles
(or the active muscle's, or the muscles through the active point) do over
the joint's range, recomputed live while a point or body is dragged.

    LIVE.request()        # the depsgraph handler: something moved, recompute soon
    LIVE.flush(context)   # the timer: recompute now if asked (what the panel shows)
    panel_rows(LIVE)      # the panel's numbers at each joint's current angle
    chart_lines(curves, angle, (x, y, w, h))   # the viewport chart, 2D segments

The recompute (`LiveAnalysis.refresh`) reads the scene into a spec and has
the core sweep only the shown joints (`analysis.analyse(..., two_joint_grids=
False)`); lab/bench_analysis.py times it. A depsgraph update that touches
a frog object asks for one; a timer DEBOUNCE_S later does it, so a drag that
sends an update per mouse move costs one recompute per DEBOUNCE_S. In
background mode no timer fires: call `flush` yourself.

Colours: `frog_addon.model.colours` (extensors red, flexors blue, a flip
yellow; the CLI's moment-arm figure uses the same); a muscle's curve takes
its colour from its sign angle by angle, and the viewport overlay colours the
muscle by its sign at the current angle.
"""

import math
import time

import bpy
import numpy as np

from ..adapters import blender_to_core
from ..frog_addon.model.colours import EXTENSOR, FLEXOR, NEAR_ZERO  # noqa: F401 (the chart's colours)
from ..frog_addon.model.colours import arm_colour as _arm_colour
from .authoring import FrogPanel, wrapped_label
from .drawing import ViewportDrawing

DEBOUNCE_S = 0.1
FRAME = (0.8, 0.8, 0.8, 0.9)
CURRENT = (1.0, 1.0, 1.0, 1.0)
ROLES_SHOWN = ("JOINT", "MUSCLE", "POINT", "WRAP")


def shown_joints(scene, obj, spec):
    """The joints the panel shows for the active object, in model order."""
    from ..frog_addon.sim.analysis import crossed_joints

    role = obj.frog.role
    if role == "JOINT":
        return [obj.name] if obj.name in {j.name for j in spec.joints} else []
    if role == "WRAP":
        return [obj.frog.joint.name] if obj.frog.joint else []
    if role == "MUSCLE":
        muscles = [obj.name]
    elif role == "POINT":
        muscles = [m.name for m in blender_to_core.frog_objects(scene, "MUSCLE")
                   if obj in blender_to_core.muscle_point_objects(m)]
    else:
        return []
    joints = []
    for muscle in spec.muscles:
        if muscle.name in muscles:
            joints += [j for j in crossed_joints(spec, muscle) if j not in joints]
    order = [j.name for j in spec.joints]
    return sorted(joints, key=order.index)


class LiveAnalysis:
    """The panel's state: the last recompute's curves, for which object."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.target = ""
        self.curves = []
        self.angles_rad = {}
        self.message = ""
        self.recomputes = 0
        self.last_ms = 0.0
        self.requested = False

    def request(self, *_args):
        """Ask for a recompute DEBOUNCE_S from now (one, however many asks)."""
        if self.requested:
            return
        self.requested = True
        if not bpy.app.timers.is_registered(_timer):
            bpy.app.timers.register(_timer, first_interval=DEBOUNCE_S)

    def flush(self, context):
        if self.requested:
            self.requested = False
            self.refresh(context)

    def refresh(self, context):
        """Recompute the curves for the active object now."""
        started = time.perf_counter()
        self.recomputes += 1
        self.curves, self.angles_rad, self.message = [], {}, ""
        obj = context.active_object
        self.target = obj.name if obj is not None else ""
        if obj is None or obj.frog.role not in ROLES_SHOWN:
            self.message = "Make a joint, muscle, point or wrap active"
            return
        try:
            from ..frog_addon.model.validation import ModelError, check
            from ..frog_addon.sim.analysis import analyse
        except ImportError as error:
            self.message = f"MuJoCo is not importable here ({error})"
            return
        scene = context.scene
        spec, problems = blender_to_core.read_spec(scene)
        if problems:
            self.message = f"Fix the model first: {problems[0]}"
            return
        try:
            check(spec)
        except ModelError as error:
            self.message = f"Fix the model first: {error.problems[0]}"
            return
        joints = shown_joints(scene, obj, spec)
        if not joints:
            self.message = f"{obj.name} crosses no joint"
            return
        from ..frog_addon.sim.mjcf import MJCFBuildError

        try:
            self.curves = list(analyse(spec, joints, two_joint_grids=False).joints)
        except MJCFBuildError as error:
            from ..operators.problems import compile_problem

            self.message = f"Fix the model first: {compile_problem(spec, error)}"
            return
        self.angles_rad = {
            name: blender_to_core.joint_angle_now(scene.objects[name]) for name in joints
        }
        self.last_ms = 1000.0 * (time.perf_counter() - started)

    def sign_colour(self, muscle):
        """The colour of the muscle's moment arm at the current angle of the
        first shown joint it crosses; None if it crosses none of them."""
        for curves in self.curves:
            if muscle in curves.muscles:
                angle = self.angles_rad[curves.joint]
                arm = curves.at(angle)["moment_arms_m"][curves.muscles.index(muscle)]
                return arm_colour(curves, arm)
        return None


LIVE = LiveAnalysis()


def _timer():
    LIVE.flush(bpy.context)
    for window in getattr(bpy.context.window_manager, "windows", ()):
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()
    return None


def arm_colour(curves, arm_m):
    return _arm_colour(arm_m, curves.flexes_towards, _min_moment_arm_m())


def _min_moment_arm_m():
    from ..frog_addon.sim.analysis import MIN_MOMENT_ARM_M

    return MIN_MOMENT_ARM_M


def panel_rows(live):
    """Per shown joint: its current angle and, per muscle at that angle, the
    moment arm (mm), length (mm), pull (N) and torque (N m); the joint's most
    torque each way now (N m); and where each muscle's arm is smallest."""
    rows = []
    for curves in live.curves:
        angle = live.angles_rad[curves.joint]
        now = curves.at(angle)
        muscles = []
        for index, name in enumerate(curves.muscles):
            arms = curves.moment_arms_m[index]
            muscles.append({
                "muscle": name,
                "action": curves.action(name),
                "moment_arm_mm": 1000.0 * now["moment_arms_m"][index],
                "length_mm": 1000.0 * now["lengths_m"][index],
                "pull_n": now["pulls_n"][index],
                "torque_nm": now["torques_nm"][index],
                "smallest_arm_mm": 1000.0 * float(abs(arms).min()),
                "range_mm": (1000.0 * float(arms.min()), 1000.0 * float(arms.max())),
                "flips": bool(abs(arms).min() < _min_moment_arm_m()
                              or arms.min() * arms.max() < 0),
            })
        rows.append({
            "joint": curves.joint,
            "angle_deg": math.degrees(angle),
            "flexing_nm": float(np.interp(angle, curves.angles_rad, curves.flexing_torque_nm)),
            "extending_nm": float(np.interp(angle, curves.angles_rad, curves.extending_torque_nm)),
            "muscles": muscles,
        })
    return rows


def chart_scales(curves):
    """(largest |moment arm| in m, largest torque either way in N m): what
    the chart's two halves are scaled to (its labels say so)."""
    arm = float(np.abs(curves.moment_arms_m).max()) if curves.muscles else 0.0
    torque = float(max(curves.extending_torque_nm.max(), curves.flexing_torque_nm.max()))
    return max(arm, 1e-12), max(torque, 1e-12)


def chart_labels(curves, angle_rad, box):
    """[(text, x, y)]: what the chart's parts are, and their scales."""
    x, y, width, height = box
    arm, torque = chart_scales(curves)
    return [
        (f"{curves.joint} at {math.degrees(angle_rad):.1f} deg: moment arm r,"
         f" +-{arm * 1000:.1f} mm", x + 4, y + height - 14),
        (f"most torque each way, 0 to {torque:.3f} N m", x + 4, y + 0.5 * height - 14),
    ]


def chart_lines(curves, angle_rad, box):
    """The chart of one joint in a screen box (x, y, width, height), as
    [(colour, [p0, p1, p2, p3, ...])] segment pairs: the moment arms (top
    half, zero in its middle; each segment coloured by its sign there) and
    the joint's most torque each way (bottom half, from zero: extending red,
    flexing blue), a frame around each half, the zero line, and the current
    angle as a white line with a white tick on every muscle's curve."""
    x, y, width, height = box
    low, high = float(curves.angles_rad[0]), float(curves.angles_rad[-1])
    half = 0.5 * height
    arm_top, torque_top = chart_scales(curves)

    def to_x(angle):
        return x + width * (angle - low) / (high - low)

    def to_arm_y(arm):
        return y + half + half * (0.5 + 0.4 * float(arm) / arm_top)

    def to_torque_y(torque):
        return y + half * (0.05 + 0.8 * float(torque) / torque_top)

    groups = []
    for bottom in (y, y + half):
        corners = [(x, bottom), (x + width, bottom), (x + width, bottom + half), (x, bottom + half)]
        groups.append((FRAME, [p for i in range(4) for p in (corners[i], corners[(i + 1) % 4])]))
    groups.append((FRAME, [(x, to_arm_y(0.0)), (x + width, to_arm_y(0.0))]))
    angles = [float(a) for a in curves.angles_rad]
    for row in curves.moment_arms_m:
        for i in range(len(angles) - 1):
            colour = arm_colour(curves, 0.5 * (row[i] + row[i + 1]))
            groups.append((colour, [(to_x(angles[i]), to_arm_y(row[i])),
                                    (to_x(angles[i + 1]), to_arm_y(row[i + 1]))]))
    for colour, values in ((EXTENSOR, curves.extending_torque_nm),
                           (FLEXOR, curves.flexing_torque_nm)):
        segments = []
        for i in range(len(angles) - 1):
            segments += [(to_x(angles[i]), to_torque_y(values[i])),
                         (to_x(angles[i + 1]), to_torque_y(values[i + 1]))]
        groups.append((colour, segments))
    now_x = to_x(min(high, max(low, angle_rad)))
    ticks = [(now_x, y), (now_x, y + height)]
    for arm in curves.at(angle_rad)["moment_arms_m"]:
        ticks += [(now_x - 4, to_arm_y(arm)), (now_x + 4, to_arm_y(arm))]
    groups.append((CURRENT, ticks))
    return groups


class FROG_PT_muscle_analysis(FrogPanel, bpy.types.Panel):
    bl_label = "Muscle Analysis"

    def draw(self, context):
        layout = self.layout
        wm = context.window_manager
        obj = context.active_object
        layout.prop(wm, "frog_analysis_chart")
        if obj is not None and obj.name != LIVE.target:
            LIVE.request()
        if LIVE.message:
            wrapped_label(layout, context, LIVE.message, icon="INFO")
        # short lines: the sidebar's default width cuts a long label in its middle
        for row in panel_rows(LIVE):
            box = layout.box()
            column = box.column(align=True)
            column.label(text=f"{row['joint']} at {row['angle_deg']:.1f} deg, most torque:")
            column.label(text=f"{row['extending_nm']:.3f} N m extending,"
                         f" {row['flexing_nm']:.3f} flexing")
            for muscle in row["muscles"]:
                column = box.column(align=True)
                column.label(text=f"{muscle['muscle']} ({muscle['action']})",
                             icon="ERROR" if muscle["flips"] else "NONE")
                column.label(text=f"r {muscle['moment_arm_mm']:.2f} mm, {muscle['pull_n']:.1f} N,"
                             f" {muscle['torque_nm']:.3f} N m")
                column.label(text=f"r over the range: {muscle['range_mm'][0]:.1f} to"
                             f" {muscle['range_mm'][1]:.1f} mm")
        if LIVE.curves:
            layout.label(text=f"Recomputed in {LIVE.last_ms:.0f} ms ({LIVE.recomputes} so far)")
        layout.operator("frog.add_wrap_cylinder")
        layout.operator("frog.quick_check", icon="PLAY")
        if wm.frog_quick_check_generation:
            column = layout.column(align=True)
            column.label(text=f"Quick Check, generation {wm.frog_quick_check_generation}'s best:")
            column.label(text=f"fitness {wm.frog_quick_check_new:.2f} edited,"
                         f" {wm.frog_quick_check_old:.2f} as evolved")
            column.label(text="(lower is better)")


# --- live updates and the viewport chart ----------------------------------------


@bpy.app.handlers.persistent
def on_depsgraph_update(scene, depsgraph):
    """Ask for a recompute when a frog object (or its properties) changed;
    not while an animation plays (a bake moving every body each frame)."""
    screen = bpy.context.screen
    if not LIVE.target or (screen is not None and screen.is_animation_playing):
        return
    for update in depsgraph.updates:
        changed = update.id
        if isinstance(changed, bpy.types.Object) and changed.frog.role != "NONE":
            LIVE.request()
            return


@bpy.app.handlers.persistent
def on_load(*_args):
    """Another file: the curves shown were the old file's."""
    LIVE.reset()


CHART_BOX = (20, 20, 260, 200)


def draw_chart():
    import gpu
    from gpu_extras.batch import batch_for_shader

    if not (bpy.context.window_manager.frog_analysis_chart and LIVE.curves):
        return
    import blf

    curves = LIVE.curves[0]
    angle = LIVE.angles_rad[curves.joint]
    shader = gpu.shader.from_builtin("UNIFORM_COLOR")
    gpu.state.blend_set("ALPHA")
    for colour, segments in chart_lines(curves, angle, CHART_BOX):
        batch = batch_for_shader(shader, "LINES", {"pos": segments})
        shader.uniform_float("color", colour)
        batch.draw(shader)
    gpu.state.blend_set("NONE")
    blf.size(0, 11)
    for text, x, y in chart_labels(curves, angle, CHART_BOX):
        blf.position(0, x, y, 0)
        blf.draw(0, text)


classes = (FROG_PT_muscle_analysis,)


_chart = ViewportDrawing(draw_chart, "POST_PIXEL")


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.WindowManager.frog_analysis_chart = bpy.props.BoolProperty(
        name="Chart in the Viewport", default=True,
        description="Draw the first shown joint's moment arms and torques in the 3D view's corner",
    )
    bpy.app.handlers.depsgraph_update_post.append(on_depsgraph_update)
    bpy.app.handlers.load_post.append(on_load)
    _chart.add()


def unregister():
    _chart.remove()
    if on_depsgraph_update in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(on_depsgraph_update)
    if on_load in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(on_load)
    if bpy.app.timers.is_registered(_timer):
        bpy.app.timers.unregister(_timer)
    LIVE.reset()
    del bpy.types.WindowManager.frog_analysis_chart
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
