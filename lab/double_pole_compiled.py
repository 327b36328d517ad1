"""EpisodePool.step compiled with numba: the same bits, without numpy's per-call cost.

The numpy step (lab/double_pole.py) makes about 400 array calls per action;
each costs about a microsecond whatever the width, and each also writes its
temporaries, so a pool step costs a millisecond or more even when only one
episode runs (a champion's 100,000-step test, a CMA-ES run of 15 networks) and
about 1.5 microseconds a slot when wide. Here one compiled loop does the same
for each running slot.

The same bits: every value is computed by the same IEEE operations (+ - * /,
comparisons, abs, rint, ldexp), in the same order, as the numpy step and
portable_math compute them, element by element; numba leaves floating point
unfused and unreordered unless fastmath is asked for, which it is not here.
tests/lab/test_double_pole.py checks the two steps against each other, bit
for bit, on random networks and starts of every task and network.

Differences that change no result: slots whose episode ended are not stepped
(the numpy step steps their zeroed state too and then ignores it), and the
sine and cosine are chosen per element (portable_math.sin_cos_small takes the
first-quadrant kernels only when every element of the array is small; both
give sin_cos's bits).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from frog_addon.model import portable_math as pm
from lab import double_pole_physics as physics

# numba freezes global arrays into the compiled code (tuples indexed in a
# loop cost it several times more).
_EXPM1 = np.array(pm.EXPM1_TERMS)
_SIN_FIRST, _SIN_REST = pm.SIN[0], np.array(pm.SIN[1:])
_COS = np.array(pm.COS)
# 2**e for e = 0 .. 600, exact: m * 2**a * 2**b is ldexp(m, a + b) to the bit
# (products by powers of two are exact until they overflow, to inf, as
# ldexp's), without numba's math.ldexp, which costs as much as the rest of
# the sigmoid.
_POWERS_OF_TWO = 2.0 ** np.arange(601)
_PIO2_PARTS = tuple((float(a), float(b)) for a, b in pm.PIO2_PARTS)
_INV_LN2, _LN2_HI, _LN2_LO = pm.INV_LN2, pm.LN2_HI, pm.LN2_LO
_INV_PIO2, _SIGMOID_SATURATION = pm.INV_PIO2, pm.SIGMOID_SATURATION

_ML = tuple(float(v) for v in physics.POLE_ML[:, 0])
_M075 = tuple(float(v) for v in physics.POLE_075_MASS[:, 0])
_MASS = (physics.POLE1_MASS, physics.POLE2_MASS)
_HALF_LENGTH = (physics.POLE1_HALF_LENGTH, physics.POLE2_HALF_LENGTH)
_HALF_TAU, _TAU, _SIXTH_TAU = 0.5 * physics.TAU, physics.TAU, physics.TAU / 6.0
_FORCE_SPAN = 2 * physics.FORCE_MAGNITUDE
_GRAVITY, _POLE_FRICTION, _CART_MASS = physics.GRAVITY, physics.POLE_FRICTION, physics.CART_MASS
_TRACK_LIMIT, _ANGLE_LIMIT = physics.TRACK_LIMIT, physics.ANGLE_LIMIT
_RK4_STEPS_PER_ACTION = physics.RK4_STEPS_PER_ACTION


@njit(cache=True)
def _horner(x, c):
    total = c[len(c) - 1] * x
    total = total + c[len(c) - 2]
    for i in range(len(c) - 3, -1, -1):
        total = total * x
        total = total + c[i]
    return total


@njit(cache=True)
def _sigmoid(x):
    y = abs(x)
    if y > _SIGMOID_SATURATION:
        y = _SIGMOID_SATURATION
    k = np.rint(y * _INV_LN2)
    r = (y - k * _LN2_HI) - k * _LN2_LO
    p = r + (r * r) * _horner(r, _EXPM1)
    exponent = 0 if math.isnan(k) else int(k)  # 0 .. 1154
    half = exponent // 2
    scaled = ((1.0 + p) * _POWERS_OF_TWO[half]) * _POWERS_OF_TWO[exponent - half]
    lower = 1.0 / (1.0 + scaled)
    return lower if x < 0.0 else 1.0 - lower


@njit(cache=True)
def _kernel_sin(x, y):
    z = x * x
    v = z * x
    r = _horner(z, _SIN_REST)
    return x - ((z * (0.5 * y - v * r) - y) - v * _SIN_FIRST)


@njit(cache=True)
def _kernel_cos(x, y):
    z = x * x
    r = z * _horner(z, _COS)
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


@njit(cache=True)
def _sin_cos(x):
    n = np.rint(x * _INV_PIO2)
    if n == 0.0:  # sin_cos_small's case, and sin_cos's: hi = x + 0.0, lo = 0
        hi = x + 0.0
        return _kernel_sin(hi, 0.0), _kernel_cos(hi, 0.0)
    reduced = x
    tail = 0.0
    for part, part_tail in _PIO2_PARTS:
        before = reduced
        product = n * part
        reduced = before - product
        tail = n * part_tail - ((before - reduced) - product)
    hi = reduced - tail
    lo = (reduced - hi) - tail
    quadrant = int(n) % 4
    s, c = _kernel_sin(hi, lo), _kernel_cos(hi, lo)
    if quadrant & 1 == 1:
        s, c = c, s
    if quadrant >= 2:
        s = -s
    if quadrant == 1 or quadrant == 2:
        c = -c
    return s, c


@njit(cache=True)
def _derivatives(s, force, cart_friction, out):
    """out = d(state)/dt of one slot's state s (6,), as double_pole.derivatives."""
    sin1, cos1 = _sin_cos(s[2])
    sin2, cos2 = _sin_cos(s[4])
    td1, td2 = s[3], s[5]
    g_sin1, g_sin2 = _GRAVITY * sin1, _GRAVITY * sin2
    friction1 = (_POLE_FRICTION * td1) / _ML[0]
    friction2 = (_POLE_FRICTION * td2) / _ML[1]
    fi1 = ((_ML[0] * td1) * td1) * sin1 + (_M075[0] * cos1) * (friction1 + g_sin1)
    fi2 = ((_ML[1] * td2) * td2) * sin2 + (_M075[1] * cos2) * (friction2 + g_sin2)
    mi1 = _MASS[0] * (1 - (0.75 * cos1) * cos1)
    mi2 = _MASS[1] * (1 - (0.75 * cos2) * cos2)
    if cart_friction:
        force = force - cart_friction * (1.0 if s[1] >= 0 else -1.0)
    x_acc = ((force + fi1) + fi2) / ((mi1 + mi2) + _CART_MASS)
    out[0] = s[1]
    out[1] = x_acc
    out[2] = td1
    out[3] = (-0.75 * (((x_acc * cos1) + g_sin1) + friction1)) / _HALF_LENGTH[0]
    out[4] = td2
    out[5] = (-0.75 * (((x_acc * cos2) + g_sin2) + friction2)) / _HALF_LENGTH[1]


@njit(cache=True)
def _rk4_step(s, force, cart_friction, k1, k2, k3, k4, scratch):
    _derivatives(s, force, cart_friction, k1)
    for r in range(6):
        scratch[r] = s[r] + _HALF_TAU * k1[r]
    _derivatives(scratch, force, cart_friction, k2)
    for r in range(6):
        scratch[r] = s[r] + _HALF_TAU * k2[r]
    _derivatives(scratch, force, cart_friction, k3)
    for r in range(6):
        scratch[r] = s[r] + _TAU * k3[r]
    _derivatives(scratch, force, cart_friction, k4)
    for r in range(6):
        s[r] = s[r] + _SIXTH_TAU * (((k1[r] + 2.0 * k2[r]) + 2.0 * k3[r]) + k4[r])


@njit(cache=True)
def step(
    n, state, hidden, weights, output_weights, steps, max_steps, live, recent,
    input_scale, bias, min_force, cart_friction, elman, passes, ended,
):
    """One action of the live slots among the first n, in place; ended[slot]
    is set where an episode ended. Returns the number of live slots stepped."""
    n_hidden = hidden.shape[0]
    n_inputs = weights.shape[0] - n_hidden
    values = np.empty(weights.shape[0])
    new_hidden = np.empty(n_hidden)
    s = np.empty(6)
    k1, k2, k3, k4, scratch = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    stepped = 0
    window = recent.shape[1]
    for slot in range(n):
        ended[slot] = False
        if not live[slot]:
            continue
        stepped += 1
        for r in range(6):
            s[r] = state[r, slot]
        values[0] = s[0] * input_scale[0]
        values[1] = s[2] * input_scale[1]
        values[2] = s[4] * input_scale[2]
        values[3] = bias
        for i in range(n_hidden):
            new_hidden[i] = hidden[i, slot]
        for _ in range(passes):
            for i in range(n_hidden):
                values[n_inputs + i] = new_hidden[i]
            for i in range(n_hidden):
                total = weights[0, i, slot] * values[0]
                for j in range(1, n_inputs + n_hidden):
                    total = total + weights[j, i, slot] * values[j]
                new_hidden[i] = _sigmoid(total)
        for i in range(n_hidden):
            hidden[i, slot] = new_hidden[i]
        if elman:
            activation = output_weights[0, slot] * new_hidden[0]
            for i in range(1, n_hidden):
                activation = activation + output_weights[i, slot] * new_hidden[i]
            action = _sigmoid(activation)
        else:
            action = new_hidden[0]
        force = (action - 0.5) * _FORCE_SPAN
        if min_force and abs(force) < min_force:
            force = min_force if force >= 0 else -min_force
        for _ in range(_RK4_STEPS_PER_ACTION):
            _rk4_step(s, force, cart_friction, k1, k2, k3, k4, scratch)
        for r in range(6):
            state[r, slot] = s[r]
        recent[slot, steps[slot] % window] = ((abs(s[0]) + abs(s[1])) + abs(s[2])) + abs(s[3])
        inside = (
            abs(s[0]) <= _TRACK_LIMIT
            and abs(s[2]) <= _ANGLE_LIMIT
            and abs(s[4]) <= _ANGLE_LIMIT
        )
        if inside:
            steps[slot] += 1
        ended[slot] = not inside or steps[slot] >= max_steps[slot]
    return stepped
