"""What a replayed frog did, in numbers: jumps, distances, heights.

The one definition of a *jump* in the project lives here: an airborne phase,
i.e. a run of control frames in which no frog geom touches the floor, lasting
at least `JumpRule.min_flight_s`, whose highest head position is at least
`JumpRule.min_head_rise_m` above the head's lowest point since the previous
jump landed (the crouch the jump started from: a frog's head rises mostly
while its feet still push, so the height at the last contact frame would miss
most of the rise; and a toe lifting for a frame or two during the push-off
must not reset the crouch).

  from frog_addon.sim.metrics import episode_metrics, airborne_phases
  metrics = episode_metrics(load_trajectory("runs/x"))      # EpisodeMetrics
  metrics.jumps, metrics.forward_distance_m, metrics.max_head_height_m
  for phase in airborne_phases(trajectory): phase.is_jump, phase.duration_s

Sharp edges: contact is sampled once per control frame (1/60 s), not at every
physics step, so a touch shorter than a frame can be missed and a flight's
duration is known to a frame. Needs `Trajectory.floor_contact` (trajectory
version 2): an older file raises MetricsError naming `replay` to rerun.
numpy only; no MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..model.muscle import DEFAULT_MAX_PULL_PER_U

# How far past its range's end any joint of the shipped physics goes, at most
# (docs/model.md, "Joint limits"): what the joint-limit study chose the limits
# by, and what the tests hold the physics and the shipped gaits to.
RANGE_EXCESS_BOUND_RAD = math.radians(2.0)

# The paper's repeated jumping: an episode with at least this many jumps (the
# paper's muscle frog jumps again and again; a frog that jumps once or twice
# from its crouch and then stops has not found it).
GAIT_JUMPS = 5


def beyond_range(angles_rad: np.ndarray, ranges_rad: np.ndarray) -> np.ndarray:
    """How far each angle is past its joint's range (0 inside): `angles_rad`
    (..., joints), e.g. a Trajectory's joint_angle_rad, and `ranges_rad`
    (joints, 2) as (low, high), in the same joint order."""
    ranges_rad = np.asarray(ranges_rad, dtype=np.float64)
    low, high = ranges_rad[:, 0], ranges_rad[:, 1]
    return np.maximum(0.0, np.maximum(low - angles_rad, angles_rad - high))


class MetricsError(ValueError):
    """A trajectory lacks what the metrics need; the message says what to do."""


@dataclass(frozen=True)
class JumpRule:
    """When an airborne phase counts as a jump."""

    min_flight_s: float = 0.1
    """Shortest flight (6 control frames at 60 Hz): shorter ones are bounces and skips."""
    min_head_rise_m: float = 0.02
    """Least rise of the head, from its lowest point since the previous
    jump landed, to its highest point in this flight."""

    def min_frames(self, control_step_s: float) -> int:
        # the small tolerance keeps 0.1 s / (1/60 s) at 6 frames despite rounding
        return max(1, math.ceil(self.min_flight_s / control_step_s - 1e-9))


@dataclass(frozen=True)
class AirbornePhase:
    """Frames first..last (inclusive) with no floor contact at all."""

    first_frame: int
    last_frame: int
    duration_s: float
    """Frames in the air times the control step."""
    head_rise_m: float
    """Highest head height in the phase minus the lowest since the previous
    jump landed (since frame 0 before the first jump)."""
    forward_m: float
    """Head x at the first contact after the phase (or the last frame) minus
    at the last contact before it (frame 0 if the episode starts airborne)."""
    is_jump: bool


@dataclass(frozen=True)
class EpisodeMetrics:
    """One replayed episode. Distances in metres; fitness lower is better."""

    cumulative_distance_m: float
    """The head's distance to the light summed over the control steps: the fitness."""
    forward_distance_m: float
    """Head x at the last frame minus at frame 0 (towards the light is +)."""
    jumps: int
    max_head_height_m: float
    """Highest head position above the floor (z) over the episode."""
    airborne_phases: int
    """Every phase without floor contact, jumps or not."""
    airborne_time_s: float

    def as_dict(self) -> dict:
        return asdict(self)


def airborne_phases(trajectory, rule: JumpRule = JumpRule()) -> list[AirbornePhase]:
    """Every maximal run of frames without floor contact, marked jump or not.

    The rise is measured from the head's lowest point between the landing
    of the previous jump (frame 0 before the first) and this phase's first
    frame; phases that are no jump do not move that start. A phase still
    airborne at the last frame is kept: it counts if it already meets the
    rule.
    """
    contact = _floor_contact(trajectory)
    head = np.asarray(trajectory.head_position_m, dtype=np.float64)
    step = float(trajectory.control_step_s)
    min_frames = rule.min_frames(step)
    phases = []
    frame, n = 0, len(contact)
    crouch_from = 0  # where the search for the lowest head point starts
    while frame < n:
        if contact[frame]:
            frame += 1
            continue
        first = frame
        while frame < n and not contact[frame]:
            frame += 1
        last = frame - 1
        take_off = max(first - 1, 0)
        landing = min(last + 1, n - 1)
        frames_in_air = last - first + 1
        crouch = float(head[crouch_from : first + 1, 2].min())
        rise = float(head[first : last + 1, 2].max() - crouch)
        is_jump = frames_in_air >= min_frames and rise >= rule.min_head_rise_m
        if is_jump:
            crouch_from = last + 1  # the landing frame: the next crouch starts there
        phases.append(
            AirbornePhase(
                first_frame=first,
                last_frame=last,
                duration_s=frames_in_air * step,
                head_rise_m=rise,
                forward_m=float(head[landing, 0] - head[take_off, 0]),
                is_jump=is_jump,
            )
        )
    return phases


def cumulative_distance(trajectory) -> float:
    """The fitness recomputed from the head positions: the sum over frames
    1..end of the head's distance to the light (frame 0 is before any step)."""
    head = np.asarray(trajectory.head_position_m, dtype=np.float64)
    light = np.asarray(trajectory.light_position_m, dtype=np.float64)
    return float(np.linalg.norm(head[1:] - light, axis=1).sum())


def episode_metrics(trajectory, rule: JumpRule = JumpRule()) -> EpisodeMetrics:
    """The numbers of one episode; the cumulative distance is the recorded
    fitness (inf for a diverged episode)."""
    phases = airborne_phases(trajectory, rule)
    head = np.asarray(trajectory.head_position_m, dtype=np.float64)
    return EpisodeMetrics(
        cumulative_distance_m=float(trajectory.fitness),
        forward_distance_m=float(head[-1, 0] - head[0, 0]),
        jumps=sum(phase.is_jump for phase in phases),
        max_head_height_m=float(head[:, 2].max()),
        airborne_phases=len(phases),
        airborne_time_s=float(sum(phase.duration_s for phase in phases)),
    )


def _floor_contact(trajectory) -> np.ndarray:
    contact = getattr(trajectory, "floor_contact", None)
    if contact is None:
        raise MetricsError(
            "the trajectory has no floor_contact (a version 1 file): replay the run again "
            "with `python -m frog_addon replay RUN` to record it"
        )
    contact = np.asarray(contact, dtype=bool)
    if contact.shape != (len(trajectory.head_position_m),):
        raise MetricsError(
            f"floor_contact has shape {contact.shape}, want one flag per frame "
            f"({len(trajectory.head_position_m)},)"
        )
    return contact


def head_top_speed_m_s(trajectory) -> float:
    """The head's fastest speed between two control frames (m/s); inf where a
    position is not finite."""
    head = np.asarray(trajectory.head_position_m, dtype=float)
    times = np.asarray(trajectory.time_s, dtype=float)
    if len(head) < 2:
        return 0.0
    if not np.all(np.isfinite(head)):
        return math.inf
    steps = np.sqrt(np.sum(np.diff(head, axis=0) ** 2, axis=1))
    return float(np.max(steps / np.maximum(np.diff(times), 1e-12)))


def muscle_speed_bound_m_s(spec) -> float:
    """The fastest the creature's muscles could throw it: every muscle's
    largest pull (max_pull, else 2 U) over its whole natural length (or its
    path's length) turned into kinetic energy of the whole creature at once,
    plus its fall from the start height of its highest body. One full stroke
    of every muscle together: a real push-off gives far less (the shipped
    example runs' heads: at most 2.34 of the paper frog's 15.3 m/s)."""
    from ..model.plausibility import STANDARD_GRAVITY_M_S2, creature_weight_n
    from ..model.presets import path_length_m

    mass = creature_weight_n(spec) / STANDARD_GRAVITY_M_S2
    work = 0.0
    for muscle in spec.muscles:
        pull = muscle.max_pull_n or DEFAULT_MAX_PULL_PER_U * muscle.max_force_n
        length = muscle.natural_length_m or path_length_m(muscle.path)
        work += pull * length
    height = max((b.position_m[2] + max(b.semi_axes_m) for b in spec.bodies), default=0.0)
    fall = 2.0 * max(spec.environment.gravity_m_s2, 0.0) * max(height, 0.0)
    return math.sqrt(2.0 * work / mass + fall)


def implausible_speed_message(trajectory, spec) -> str | None:
    """What to say when the replayed head moved faster than the creature's
    muscles could ever throw it (`muscle_speed_bound_m_s`: a numerical
    instability, not a jump), else None."""
    fastest = head_top_speed_m_s(trajectory)
    bound = muscle_speed_bound_m_s(spec)
    if fastest <= bound:
        return None
    return (
        f"the head moved at {fastest:.3g} m/s, faster than all the muscles' work at once could"
        f" throw this creature ({bound:.3g} m/s): the simulation is numerically unstable, not"
        " a jump; lower the muscle forces U (or raise the physics substeps) and evolve again"
    )
