"""The colours of a muscle's action, one convention for every picture of it:
the Muscle Analysis panel's chart, the viewport overlay and the CLI's
moment-arm figure (`moment-arms --plot`).

- an extensor (its moment arm opens the joint) red, a flexor (it folds the
  joint) blue, by the sign of the moment arm angle by angle, so that a flip
  shows as a change of colour;
- a moment arm nearer zero than `analysis.MIN_MOMENT_ARM_M` (where the sign
  flips, which Validate refuses) yellow;
- a joint without a fold direction (its bodies' centres on its axis): a
  moment arm > 0 blue, < 0 red.

RGBA in [0, 1]; matplotlib takes them as they are.
"""

EXTENSOR = (0.9, 0.2, 0.15, 1.0)
FLEXOR = (0.2, 0.4, 0.95, 1.0)
NEAR_ZERO = (1.0, 0.85, 0.1, 1.0)


def arm_colour(moment_arm_m: float, flexes_towards: int, min_moment_arm_m: float):
    """The colour of one moment arm about a joint (`JointCurves.flexes_towards`)."""
    if abs(moment_arm_m) < min_moment_arm_m:
        return NEAR_ZERO
    folds = flexes_towards if flexes_towards else 1
    return FLEXOR if moment_arm_m * folds > 0 else EXTENSOR
