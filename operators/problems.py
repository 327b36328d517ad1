"""Reporting a model's problems, shared by the operators: the scene's
problems found, shown in the Frog panel's list, summed up in an operator's
report, and the "fix the model first" refusals of the operators that need a
valid model (export, evolve, Quick Check, ...)."""

import re

from ..adapters import blender_to_core
from ..frog_addon.model.validation import Problem, errors, validate


def scene_problems(scene):
    """Every problem of the scene's frog: the adapter's and the core's, the
    moment-arm checks included where MuJoCo can be imported."""
    spec, problems = blender_to_core.read_spec(scene)
    try:
        # imported here: the add-on registers even where mujoco cannot be imported
        from ..frog_addon.sim.physics_checks import validate_model
    except ImportError as error:
        unchecked = Problem(
            "model", "", f"the moment arms were not checked: MuJoCo is not importable ({error})",
            severity="warning",
        )
        return spec, problems + validate(spec) + [unchecked]
    from ..frog_addon.sim.mjcf import MJCFBuildError

    try:
        return spec, problems + validate_model(spec)
    except MJCFBuildError as error:
        return spec, problems + validate(spec) + [compile_problem(spec, error)]


def compile_problem(spec, error):
    """MuJoCo's refusal of the model's MJCF as an error naming the element it
    names (a muscle's tendon, a body, a joint), for the panel's list."""
    text = str(error)
    match = re.search(r"Element name '([^']+)'", text) or re.search(r"'([^']+)'", text)
    name = match.group(1) if match else ""
    kinds = {m.name: "muscle" for m in spec.muscles}
    kinds.update({b.name: "body" for b in spec.bodies})
    kinds.update({j.name: "joint" for j in spec.joints})
    kind = kinds.get(name, "model")
    reason = text.removeprefix("MuJoCo rejected the generated MJCF: ").splitlines()[0]
    return Problem(kind, name if kind != "model" else "",
                   f"MuJoCo cannot compile the model ({reason}); undo the last change or"
                   " delete what it names")


def show_problems(context, problems):
    """Fill the panel's list (on the window manager, not in the scene)."""
    wm = context.window_manager
    wm.frog_problems.clear()
    for problem in problems:
        item = wm.frog_problems.add()
        item.message = str(problem)
        item.severity = problem.severity
        target = blender_to_core.object_for_problem(context.scene, problem)
        item.object_name = target.name if target else ""
    wm.frog_validated = True


def first_lines(problems, count=3):
    """The first `count` problems on one line, for an operator's report."""
    shown = "; ".join(str(p) for p in problems[:count])
    more = ""
    if len(problems) > count:
        more = f" (and {len(problems) - count} more, see the Frog panel)"
    return shown + more


def structurally_valid_spec(operator, scene):
    """The scene's model if the structural checks find no error (the
    moment-arm checks are not run), else None, the errors reported."""
    spec, problems = blender_to_core.read_spec(scene)
    problems = errors(problems + validate(spec))
    if problems:
        operator.report({"ERROR"}, f"Fix the model first: {first_lines(problems)}")
        return None
    return spec


def report_errors(operator, found, refusal, noun="error(s)"):
    """Report the errors `found` as "`refusal`, N `noun`: the first ones"."""
    operator.report({"ERROR"}, f"{refusal}, {len(found)} {noun}: {first_lines(found)}")


def valid_spec(operator, context):
    """The scene's model if every check (the moment arms included) finds no
    error; else None, the problems listed in the panel and the errors reported."""
    spec, problems = scene_problems(context.scene)
    if errors(problems):
        show_problems(context, problems)
        report_errors(operator, errors(problems), "Fix the model first")
        return None
    return spec


def mujoco_missing(error):
    """What to say when the core's MuJoCo parts cannot be imported."""
    return (f"MuJoCo is not importable here ({error}); install the Frog Jump extension zip"
            " built for this platform, which bundles mujoco-core")
