"""Double pole balancing without velocity inputs: the external check of the
evolution algorithms (lab/bench_double_pole.py).

A benchmark task, not part of the add-on (so not in the extension zip): used by
lab/bench_double_pole.py and tests/lab/test_double_pole.py.

Two poles of different lengths hinged side by side on a cart, the network sees
only the cart position and the two pole angles (not the velocities), so it must
be recurrent to balance. Equations of Wieland (1991) in the conventions of
Gomez's ESP and Stanley's NEAT code. Every episode runs in an EpisodePool,
which steps all the networks handed to it together, one numpy batch, whatever
task each is on (a generation's 1,000-step episodes, a champion's
100,000-step test, the 625 generalisation starts), each in its own slot:

  pool = EpisodePool()
  request = pool.submit(genomes, max_steps=1000, jiggle=True)   # genomes (P, H, L)
  while not pool.done(request):
      pool.step()
  steps, jiggle = pool.pop(request)     # actions balanced (P,), the damping window's sums
  damping_fitness(steps, jiggle)        # Gruau et al.'s, to be maximised
  balance_steps(genomes, 100_000)       # one request, run to its end
  generalisation_successes(genome)      # of the 625 test starts, how many held

Constants (SI units): cart M = 1 kg, poles m1 = 0.1 kg and m2 = 0.01 kg, half
lengths 0.5 m and 0.05 m, pole hinge friction mu_p = 2e-6, no cart friction,
g = -9.8 m/s^2 (the sign of the NEAT/ESP code's equations). State rows
[x, dx, theta1, dtheta1, theta2, dtheta2] (6, n), starting at theta1 = 0.07
rad, the rest 0. One action: the network's output a in [0, 1] gives the force
F = (a - 0.5) * 20 N, held for two RK4 steps of tau = 0.01 s. The episode
fails when |x| > 2.4 m or |theta1| or |theta2| > 0.628329 rad (36 degrees).
Network inputs: x / 4.8, theta1 / 0.52, theta2 / 0.52 and the bias 0.5
(NEAT's; ESP 3.0's and CoSyNE 1.1's CartPole.C feed others and start at
4.0156 degrees: the tasks ESP3 and COSYNE11 below).

The networks are the frog's Elman networks (frog_addon/sim/controller.py:
sigmoid hidden units and output, ESP's neuron genomes (H, L), L = 4 + H + 1),
computed as ElmanNetworks.step computes them, term by term in the same order,
so a network's actions are ElmanNetworks' to the bit; networks of fewer hidden
units than the pool's widest are padded with zero weights, which add exact
zeros. Sines and cosines are portable_math's (the same bits on every CPU).

Sharp edges:

- balance_steps() counts the actions after which the system is still inside
  the bounds, so a network that fails on its first action scores 0 and a
  solver scores max_steps. (NEAT's loop also counts the failing action; the
  difference is one step and never changes which network is better; ESP
  3.0's and CoSyNE 1.1's loops count it too.)
- The fitness of the task is steps balanced, to be *maximised*; ESP here
  minimises, so balance_cost() = -steps: cost = -fitness, the one shift under
  which ESP's lesion test on costs (remove a unit if the lesioned cost is at
  most c + 0.2 |c|) is ESP 3.0's on fitness (lesioned >= 0.8 of the fitness);
  max_steps - steps would let every unit go.
- A slot whose episode ended is zeroed (state and weights): it then stays at
  the upright rest, exactly, until a new network takes it, so the pool's
  angles stay small and the sines need no argument reduction
  (portable_math.sin_cos_small, the same bits as sin_cos).
- Each network's result depends on its genome, start and length alone, not
  on which other networks share the pool or when they were submitted.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass

import numpy as np

from frog_addon.model import portable_math
from lab.double_pole_physics import (
    ANGLE_LIMIT,
    CART_MASS,
    FORCE_MAGNITUDE,
    GRAVITY,
    POLE_FRICTION,
    RK4_STEPS_PER_ACTION,
    TAU,
    TRACK_LIMIT,
)
from lab.double_pole_physics import POLE_075_MASS as _POLE_075_MASS
from lab.double_pole_physics import POLE_HALF_LENGTH as _POLE_HALF_LENGTH
from lab.double_pole_physics import POLE_MASS as _POLE_MASS
from lab.double_pole_physics import POLE_ML as _POLE_ML

INITIAL_THETA1 = 0.07
SOLVED_STEPS = 100_000
DAMPING_STEPS = 1000
DAMPING_WINDOW = 100
GENERALISATION_STEPS = 1000
GENERALISATION_NEEDED = 200
INPUT_SCALE = np.array([1 / 4.8, 1 / 0.52, 1 / 0.52])
BIAS_INPUT = 0.5
NETWORK_INPUTS = 4  # x, theta1, theta2, bias
NETWORKS = ("elman", "fully-recurrent", "fully-recurrent-2")
# Activation passes per action: ESP 3.0's FullyRecurrentNetwork relaxes twice
# (relax 2), CoSyNE 1.1's once (relax 1); each pass updates every unit from
# the inputs and the units' values of the pass before.
PASSES = {"elman": 1, "fully-recurrent": 1, "fully-recurrent-2": 2}


@dataclass(frozen=True)
class Task:
    """The conventions where the task's codes differ (the physics and the
    limits above are common to both)."""

    name: str
    input_scale: tuple[float, float, float]
    """x, theta1, theta2 are fed to the network times these."""
    bias: float
    cart_friction: float
    """mu_c: the cart's friction force, mu_c * sign(x') (sign(0) = 1), N."""
    min_force: float
    """A force of smaller magnitude is raised to this one, with its sign (0 counts as +)."""
    initial_theta1: float


# Stanley's NEAT pole2 code (and Gruau et al.'s task): the default.
NEAT = Task("neat", (1 / 4.8, 1 / 0.52, 1 / 0.52), BIAS_INPUT, 0.0, 0.0, INITIAL_THETA1)
# The two programs' CartPole.C differ. Both: |F| >= 1/256 N and a long pole
# starting at 4.0156035 "degrees" of their one_degree = 0.0174532 rad.
ORIGINAL_START = 4.0156035 * 0.0174532
ORIGINAL_MIN_FORCE = 0.0390625
# ESP 3.0's: x / 2.4, the angles / 0.628329 (36 degrees), its BIAS of 0.5, no
# cart friction (its MUC is declared and never used).
ESP3 = Task("esp3", (1 / 2.4, 1 / 0.628329, 1 / 0.628329), 0.5, 0.0, ORIGINAL_MIN_FORCE,
            ORIGINAL_START)
# CoSyNE 1.1's: x / 2.4, the angles / 0.52, a bias of 1 and the cart friction
# 0.0005 sgn(x').
COSYNE11 = Task("cosyne11", (1 / 2.4, 1 / 0.52, 1 / 0.52), 1.0, 0.0005, ORIGINAL_MIN_FORCE,
                ORIGINAL_START)
TASKS = {task.name: task for task in (NEAT, ESP3, COSYNE11)}


def initial_state(n: int, task: Task = NEAT) -> np.ndarray:
    """(6, n) starting states: theta1 = 0.07 rad (the task's), all else 0."""
    state = np.zeros((6, n))
    state[2] = task.initial_theta1
    return state


def force_from_action(action: np.ndarray, task: Task = NEAT) -> np.ndarray:
    """The network's output a in [0, 1] as a force in newtons, |F| <= 10."""
    force = (np.asarray(action, dtype=np.float64) - 0.5) * (2 * FORCE_MAGNITUDE)
    if task.min_force:
        small = np.abs(force) < task.min_force
        force = np.where(small, np.where(force >= 0, task.min_force, -task.min_force), force)
    return force


def derivatives(state: np.ndarray, force: np.ndarray, cart_friction: float = 0.0) -> np.ndarray:
    """d(state)/dt, (6, n), for states (6, n) and forces (n,) (Wieland 1991),
    with the cart's friction mu_c * sign(x') where cart_friction = mu_c > 0.
    Rows [pole 1, pole 2] of each quantity are computed together; each element
    is the same expression as written out per pole."""
    theta_dot = state[3::2]  # (2, n)
    sin, cos = portable_math.sin_cos_small(state[2::2])
    g_sin = GRAVITY * sin
    friction = POLE_FRICTION * theta_dot / _POLE_ML
    # Effective forces and masses the poles exert on the cart:
    # fi = m l theta'^2 sin + 0.75 m cos (friction + g sin), mi = m (1 - 0.75 cos^2)
    fi = _POLE_ML * theta_dot * theta_dot * sin + _POLE_075_MASS * cos * (friction + g_sin)
    mi = _POLE_MASS * (1 - 0.75 * cos * cos)
    if cart_friction:
        force = force - cart_friction * np.where(state[1] >= 0, 1.0, -1.0)
    x_acc = (force + fi[0] + fi[1]) / (mi[0] + mi[1] + CART_MASS)
    out = np.empty_like(state)
    out[0] = state[1]
    out[1] = x_acc
    out[2::2] = theta_dot
    out[3::2] = -0.75 * (x_acc * cos + g_sin + friction) / _POLE_HALF_LENGTH
    return out


def rk4_step(state: np.ndarray, force: np.ndarray, cart_friction: float = 0.0) -> np.ndarray:
    """One classical Runge-Kutta step of TAU seconds under a constant force."""
    k1 = derivatives(state, force, cart_friction)
    k2 = derivatives(state + (0.5 * TAU) * k1, force, cart_friction)
    k3 = derivatives(state + (0.5 * TAU) * k2, force, cart_friction)
    k4 = derivatives(state + TAU * k3, force, cart_friction)
    return state + (TAU / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def apply_action(state: np.ndarray, action: np.ndarray, task: Task = NEAT) -> np.ndarray:
    """The state (6, n) after one action (two RK4 steps with its force held)."""
    force = force_from_action(action, task)
    for _ in range(RK4_STEPS_PER_ACTION):
        state = rk4_step(state, force, task.cart_friction)
    return state


def within_bounds(state: np.ndarray) -> np.ndarray:
    """(n,) True where the cart is on the track and both poles are up."""
    return (
        (np.abs(state[0]) <= TRACK_LIMIT)
        & (np.abs(state[2]) <= ANGLE_LIMIT)
        & (np.abs(state[4]) <= ANGLE_LIMIT)
    )


def network_inputs(state: np.ndarray, task: Task = NEAT) -> np.ndarray:
    """(4, n): x / 4.8, theta1 / 0.52, theta2 / 0.52, bias 0.5 (no velocities;
    the task's scales and bias)."""
    inputs = np.empty((NETWORK_INPUTS, state.shape[1]))
    inputs[:3] = state[0::2] * np.array(task.input_scale)[:, None]
    inputs[3] = task.bias
    return inputs


@dataclass
class _Request:
    steps: np.ndarray  # (P,) int64, filled as its episodes end
    jiggle: np.ndarray  # (P,) the damping window's sum at the end
    remaining: int


class EpisodePool:
    """Episodes of many networks, stepped together (see module docstring).

    Slot arrays have the slot last, (..., capacity); the first `used` slots
    are stepped, the live ones and the ended ones (zeroed) between them,
    which new networks take first.
    """

    MIN_COMPACT = 1024  # slots stepped before dead ones are worth squeezing out

    def __init__(self, task: Task = NEAT, network: str = "elman", compiled: bool | None = None):
        """network: "elman" (the frog's, with an output layer: genomes (P, H,
        4 + H + 1)), "fully-recurrent" (CoSyNE 1.1's FullyRecurrentNetwork,
        relax 1) or "fully-recurrent-2" (ESP 3.0's, relax 2: two activation
        passes per action); these have no output layer, the action is hidden
        unit 0's activation; genomes (P, H, 4 + H)). compiled: step with
        lab/double_pole_compiled.py (numba; the same bits, much quicker),
        or with numpy; None: compiled where numba is installed."""
        if network not in NETWORKS:
            raise ValueError(f"network must be one of {NETWORKS}, got {network!r}")
        if compiled is None:
            compiled = importlib.util.find_spec("numba") is not None
        self._compiled = None
        if compiled:
            from lab import double_pole_compiled

            self._compiled = double_pole_compiled.step
        self.task = task
        self.network = network
        self.passes = PASSES[network]
        self._input_scale = np.array(task.input_scale)
        self.n_hidden = 1  # the widest network's hidden units; narrower ones are padded
        self.capacity = 0
        self.used = 0
        self._allocate(0)
        self._requests: dict[int, _Request] = {}
        self._next_request = 0
        self.finished: list[int] = []  # requests whose episodes all ended, in order
        self.slot_steps = 0  # network-actions simulated (ended slots not counted)

    def _allocate(self, capacity: int) -> None:
        h = self.n_hidden
        self.state = np.zeros((6, capacity))
        self.hidden = np.zeros((h, capacity))
        # weights[j, i, slot]: from input j (x, theta1, theta2, bias, then
        # hidden unit j - 4 at the last step) to hidden unit i
        self.weights = np.zeros((NETWORK_INPUTS + h, h, capacity))
        self.output_weights = np.zeros((h, capacity))
        self.steps = np.zeros(capacity, dtype=np.int64)
        self.max_steps = np.zeros(capacity, dtype=np.int64)
        self.live = np.zeros(capacity, dtype=bool)
        self.request = np.full(capacity, -1, dtype=np.int64)
        self.index = np.zeros(capacity, dtype=np.int64)
        self.recent = np.zeros((capacity, DAMPING_WINDOW))
        self._ended = np.zeros(capacity, dtype=bool)
        self.capacity = capacity

    def _resize(self, capacity: int, n_hidden: int) -> None:
        """New arrays of `capacity` slots and `n_hidden` units; the slots in use keep theirs."""
        keep = {
            name: getattr(self, name)[..., : self.used]
            for name in ("state", "steps", "max_steps", "live", "request", "index")
        }
        recent = self.recent[: self.used]
        old_h = self.n_hidden
        hidden, weights = self.hidden[:, : self.used], self.weights[:, :, : self.used]
        output_weights = self.output_weights[:, : self.used]
        self.n_hidden = n_hidden
        self._allocate(capacity)
        for name, values in keep.items():
            getattr(self, name)[..., : self.used] = values
        self.recent[: self.used] = recent
        self.hidden[:old_h, : self.used] = hidden
        self.weights[:NETWORK_INPUTS, :old_h, : self.used] = weights[:NETWORK_INPUTS]
        self.weights[NETWORK_INPUTS : NETWORK_INPUTS + old_h, :old_h, : self.used] = weights[
            NETWORK_INPUTS:
        ]
        self.output_weights[:old_h, : self.used] = output_weights

    # -- requests -----------------------------------------------------------

    def submit(
        self,
        genomes: np.ndarray,
        max_steps: int,
        starts: np.ndarray | None = None,
        jiggle: bool = False,
    ) -> int:
        """Episodes of the networks of neuron genomes (P, H, L) from `starts`
        (6, P) or the standard start, at most max_steps actions each; returns
        the request's number for done() and pop(). `jiggle`: the results
        include the damping window's sums (every request records them)."""
        genomes = np.asarray(genomes, dtype=np.float64)
        p, h, length = genomes.shape
        outputs = 1 if self.network == "elman" else 0
        if length != NETWORK_INPUTS + h + outputs:
            raise ValueError(
                f"double pole {self.network} networks need genomes of {NETWORK_INPUTS} inputs "
                f"(x, theta1, theta2, bias) + {h} recurrent + {outputs} output weights, "
                f"got {genomes.shape}"
            )
        request = self._next_request
        self._next_request += 1
        self._requests[request] = _Request(np.zeros(p, dtype=np.int64), np.zeros(p), p)
        if p == 0:
            self.finished.append(request)
            return request
        free = np.flatnonzero(~self.live[: self.used])
        extra = max(0, p - free.size)
        if self.used + extra > self.capacity or h > self.n_hidden:
            self._resize(max(self.capacity, 2 * (self.used + extra), 64), max(h, self.n_hidden))
        slots = np.concatenate([free[:p], np.arange(self.used, self.used + extra)])
        self.used += extra
        self.state[:, slots] = initial_state(p, self.task) if starts is None else starts
        self.hidden[:, slots] = 0.0
        self.weights[:, :, slots] = 0.0
        # genomes[n, i] = [input weights | recurrent from 0..h-1 | output]
        self.weights[:NETWORK_INPUTS, :h, slots] = genomes[:, :, :NETWORK_INPUTS].transpose(2, 1, 0)
        self.weights[NETWORK_INPUTS : NETWORK_INPUTS + h, :h, slots] = genomes[
            :, :, NETWORK_INPUTS : NETWORK_INPUTS + h
        ].transpose(2, 1, 0)
        self.output_weights[:, slots] = 0.0
        if outputs:
            self.output_weights[:h, slots] = genomes[:, :, -1].T
        self.steps[slots] = 0
        self.max_steps[slots] = max_steps
        self.live[slots] = True
        self.request[slots] = request
        self.index[slots] = np.arange(p)
        self.recent[slots] = 0.0
        return request

    def done(self, request: int) -> bool:
        return self._requests[request].remaining == 0

    def pop(self, request: int) -> tuple[np.ndarray, np.ndarray]:
        """(steps balanced (P,), the sum of |x| + |x'| + |theta1| + |theta1'|
        over the last DAMPING_WINDOW states (P,)) of a done request."""
        if not self.done(request):
            raise RuntimeError(f"request {request} is still running")
        result = self._requests.pop(request)
        return result.steps, result.jiggle

    @property
    def busy(self) -> bool:
        """Whether any episode is still running."""
        return bool(self.live[: self.used].any())

    # -- stepping -----------------------------------------------------------

    def step(self) -> None:
        """One action of every running episode; episodes that fail or reach
        their length end (their request's results are filled in)."""
        if self._compiled is not None:
            self._step_compiled()
            return
        n = self.used
        state = self.state[:, :n]
        inputs = network_inputs(state, self.task)
        # hidden = sigmoid(sum_j w_j * value_j), j over the inputs then the
        # hidden units, added one j at a time as ElmanNetworks.step does
        weights = self.weights[:, :, :n]
        hidden = self.hidden[:, :n]
        for _ in range(self.passes):
            values = np.concatenate([inputs, hidden])
            total = weights[0] * values[0]
            scratch = np.empty_like(total)
            for j in range(1, values.shape[0]):
                np.multiply(weights[j], values[j], out=scratch)
                total += scratch
            hidden = portable_math.sigmoid(total)
        self.hidden[:, :n] = hidden
        if self.network == "elman":
            output_weights = self.output_weights[:, :n]
            activation = output_weights[0] * hidden[0]
            for i in range(1, hidden.shape[0]):
                activation += output_weights[i] * hidden[i]
            action = portable_math.sigmoid(activation)
        else:
            action = hidden[0]
        with np.errstate(over="ignore", invalid="ignore"):
            state = apply_action(state, action, self.task)
        self.state[:, :n] = state
        steps = self.steps[:n]
        live = self.live[:n]
        positions = steps % DAMPING_WINDOW
        self.recent[np.arange(n), positions] = np.abs(state[:4]).sum(axis=0)
        failed = live & ~within_bounds(state)
        steps += live & ~failed
        self.slot_steps += int(live.sum())
        ended = failed | (live & (steps >= self.max_steps[:n]))
        if ended.any():
            self._end(np.flatnonzero(ended))

    def _step_compiled(self) -> None:
        n = self.used
        task = self.task
        self.slot_steps += self._compiled(
            n, self.state, self.hidden, self.weights, self.output_weights, self.steps,
            self.max_steps, self.live, self.recent, self._input_scale, task.bias,
            task.min_force, task.cart_friction, self.network == "elman", self.passes,
            self._ended,
        )
        if self._ended[:n].any():
            self._end(np.flatnonzero(self._ended[:n]))

    def _end(self, slots: np.ndarray) -> None:
        jiggle = self.recent[slots].sum(axis=1)
        requests = self.request[slots]
        for request in np.unique(requests).tolist():
            mine = requests == request
            result = self._requests[request]
            index = self.index[slots[mine]]
            result.steps[index] = self.steps[slots[mine]]
            result.jiggle[index] = jiggle[mine]
            result.remaining -= int(mine.sum())
            if result.remaining == 0:
                self.finished.append(request)
        self._free(slots)

    def cancel(self, request: int) -> None:
        """Drop a request, done or not: its running episodes end, without results."""
        self._requests.pop(request)
        if request in self.finished:
            self.finished.remove(request)
        self._free(np.flatnonzero(self.live[: self.used] & (self.request[: self.used] == request)))

    def _free(self, slots: np.ndarray) -> None:
        """End the episodes of `slots`: zeroed, for new networks to take."""
        self.live[slots] = False
        self.state[:, slots] = 0.0
        self.hidden[:, slots] = 0.0
        self.weights[:, :, slots] = 0.0
        self.output_weights[:, slots] = 0.0
        live = int(self.live[: self.used].sum())
        if self.used >= self.MIN_COMPACT and live <= self.used // 4:
            self._compact()

    def _compact(self) -> None:
        """Move the running slots to the front, so that fewer are stepped."""
        keep = np.flatnonzero(self.live[: self.used])
        for name in ("state", "hidden", "output_weights"):
            array = getattr(self, name)
            array[:, : keep.size] = array[:, keep]
        self.weights[:, :, : keep.size] = self.weights[:, :, keep]
        for name in ("steps", "max_steps", "live", "request", "index"):
            array = getattr(self, name)
            array[: keep.size] = array[keep]
        self.recent[: keep.size] = self.recent[keep]
        old = self.used
        self.used = keep.size
        self.live[self.used : old] = False
        for name in ("state", "hidden", "output_weights"):
            getattr(self, name)[:, self.used : old] = 0.0
        self.weights[:, :, self.used : old] = 0.0

    def run(self, request: int) -> tuple[np.ndarray, np.ndarray]:
        """Step until `request` is done (the others go on with it); its results."""
        while not self.done(request):
            self.step()
        return self.pop(request)


def damping_fitness(steps: np.ndarray, jiggle: np.ndarray) -> np.ndarray:
    """Gruau et al.'s (1996) damping fitness of 1,000-action episodes, to be
    maximised: f = 0.1 * steps / 1000 + 0.9 * f2, f2 = 0.75 / (sum of |x| +
    |x'| + |theta1| + |theta1'| over the last 100 states) once 100 actions
    are balanced, else 0 (NEAT's pole2 code)."""
    f2 = np.zeros(steps.shape)
    settled = (steps >= DAMPING_WINDOW) & (jiggle > 0)
    f2[settled] = 0.75 / jiggle[settled]
    return 0.1 * steps / DAMPING_STEPS + 0.9 * f2


def balance_steps(
    genomes: np.ndarray,
    max_steps: int = SOLVED_STEPS,
    starts: np.ndarray | None = None,
    **pool_options,
) -> np.ndarray:
    """Actions each network of neuron genomes (P, H, L) keeps both poles up
    and the cart on the track, (P,), from `starts` (6, P) or the standard
    start; pool_options: EpisodePool's task and network."""
    pool = EpisodePool(**pool_options)
    return pool.run(pool.submit(genomes, max_steps, starts))[0]


def generalisation_starts() -> np.ndarray:
    """The 625 start states of the generalisation test, (6, 625): x, x', theta1,
    theta1' each at 5 points of its range, theta2 = theta2' = 0 (Gruau et al.
    1996; the ranges as in Gomez's and Stanley's code)."""
    fractions = np.array([0.05, 0.25, 0.5, 0.75, 0.95])
    spans = ((4.32, 2.16), (2.70, 1.35), (0.12566304, 0.06283152), (0.30019504, 0.15009752))
    axes = [fractions * width - half for width, half in spans]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 4)
    starts = np.zeros((6, grid.shape[0]))
    starts[:4] = grid.T
    return starts


def submit_generalisation(pool: EpisodePool, genome: np.ndarray) -> int:
    """The generalisation test of one network (H, L) as a request: its 625 starts."""
    starts = generalisation_starts()
    genomes = np.broadcast_to(genome, (starts.shape[1], *genome.shape))
    return pool.submit(genomes, GENERALISATION_STEPS, starts)


def generalisation_count(steps: np.ndarray) -> int:
    """Of a generalisation request's episodes, how many held (200 make a solution)."""
    return int((steps >= GENERALISATION_STEPS).sum())


def generalisation_successes(genome: np.ndarray) -> int:
    """Of the 625 generalisation starts, how many the network of one neuron
    genome (H, L) balances for 1,000 actions."""
    pool = EpisodePool()
    return generalisation_count(pool.run(submit_generalisation(pool, genome))[0])


def balance_cost(steps: np.ndarray) -> np.ndarray:
    """The optimisers' cost of a balancing result: -steps (module docstring)."""
    return -np.asarray(steps, dtype=np.float64)
