"""The paper's virtual muscle law, in one place.

Equations (1)-(3) of the paper:

    F = U z (1 - K x - B dx/dt),   x = L - l,   z in [0, 1]

F is a pull (newtons, >= 0), l the muscle's current length, L its natural
length, K the elastic and B the viscous coefficient, U its maximum
contraction force, z the controller's activation. A muscle only pulls, so the
force is clamped to [0, max_pull].

    pull = muscle_force(z, length_m, velocity_m_s, law)
    g0, g1, g2 = affine_gain(law)     # MuJoCo's gainprm for a general actuator
    law = law_of(spec.muscle("knee_ext.L"), natural_length_m)   # a spec's muscle's MuscleLaw

MuJoCo's `general` actuator with `gaintype="affine"` produces
`ctrl * (g0 + g1 * length + g2 * velocity)`, and a positive actuator force
*lengthens* a tendon, so the actuator force is minus the pull. `affine_gain`
derives those parameters by evaluating `unclamped_pull` itself, so the MJCF and
the reference formula cannot drift apart; the pull-only clamp becomes the
actuator's `forcerange = [-max_pull, 0]`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spec import FrogSpec, VirtualMuscle

# Pull of a stretched muscle, as a multiple of U, when the muscle leaves
# max_pull_n unset: eccentric force of real muscle tops out near 1.5-2 x
# isometric.
DEFAULT_MAX_PULL_PER_U = 2.0


@dataclass(frozen=True)
class MuscleLaw:
    """The constants of one muscle: K (1/m), B (s/m), L (m), U (N), and the
    largest pull it can exert when stretched (N)."""

    elastic_k_per_m: float
    viscous_b_s_per_m: float
    natural_length_m: float
    max_force_n: float
    max_pull_n: float


def unclamped_pull(activation, length_m, velocity_m_s, law: MuscleLaw):
    """U z (1 - K (L - l) - B d(L - l)/dt): the paper's formula, unclamped.
    d(L - l)/dt = -dl/dt since L is constant."""
    shortening = law.natural_length_m - np.asarray(length_m)
    shortening_rate = -np.asarray(velocity_m_s)
    return (
        law.max_force_n
        * np.asarray(activation)
        * (1.0 - law.elastic_k_per_m * shortening - law.viscous_b_s_per_m * shortening_rate)
    )


def muscle_force(activation, length_m, velocity_m_s, law: MuscleLaw):
    """The muscle's pull in newtons, pull only: clamped to [0, max_pull]."""
    activation = np.clip(activation, 0.0, 1.0)
    return np.clip(unclamped_pull(activation, length_m, velocity_m_s, law), 0.0, law.max_pull_n)


def affine_gain(law: MuscleLaw) -> tuple[float, float, float]:
    """MuJoCo gainprm (g0, g1, g2) with ctrl*(g0 + g1 l + g2 dl/dt) == -pull.

    The law is affine in length and velocity at full activation, so its value
    at l = 0, v = 0 and its unit slopes are the coefficients.
    """
    at_origin = float(unclamped_pull(1.0, 0.0, 0.0, law))
    per_length = float(unclamped_pull(1.0, 1.0, 0.0, law)) - at_origin
    per_velocity = float(unclamped_pull(1.0, 0.0, 1.0, law)) - at_origin
    return (-at_origin, -per_length, -per_velocity)


def actuator_force_range(law: MuscleLaw) -> tuple[float, float]:
    """MuJoCo forcerange: a pull of at most max_pull, never a push."""
    return (-law.max_pull_n, 0.0)


def muscle_law(spec: FrogSpec, muscle_name: str, natural_length_m: float) -> MuscleLaw:
    return law_of(spec.muscle(muscle_name), natural_length_m)


def law_of(muscle: VirtualMuscle, natural_length_m: float) -> MuscleLaw:
    """`muscle_law` of a muscle at hand (a loop over every muscle must not look
    each one up by name: that would grow with the square of their number)."""
    max_pull = muscle.max_pull_n
    if max_pull is None:
        max_pull = DEFAULT_MAX_PULL_PER_U * muscle.max_force_n
    return MuscleLaw(
        elastic_k_per_m=muscle.elastic_k_per_m,
        viscous_b_s_per_m=muscle.viscous_b_s_per_m,
        natural_length_m=natural_length_m,
        max_force_n=muscle.max_force_n,
        max_pull_n=max_pull,
    )
