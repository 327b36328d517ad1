"""tanh, sigmoid, atan2, sin, cos and tan with the same bits on every x86-64 CPU.

numpy picks the SIMD kernels of its transcendental functions (np.tanh,
np.arctan2, np.tan, ...) by the CPU's features, and their last bits differ
between kernels; the frog's chaotic contact dynamics turn such a difference
into another evolution. The functions here use only + - * / and comparisons
(IEEE basic operations, correctly rounded by every SIMD width), each numpy
call elementwise over whole arrays, so their results depend on the inputs
alone. Polynomials and argument reductions are fdlibm's (Sun's freely
distributable libm, as in FreeBSD's msun); errors measured against long double
over dense grids are in docs/engine.md ("Portable floating point") and checked
by tests/core/test_portable_math.py.

  portable_math.tanh(x), portable_math.sigmoid(x)     # any float64 array
  portable_math.atan2(y, x)                            # finite inputs
  portable_math.sin(x), .cos(x), .tan(x), .sin_cos(x)  # |x| < 2**20 * pi / 2
  portable_math.sin_cos_small(x)                       # sin_cos's bits, quicker for |x| <= pi/4

Sharp edges: inputs are float64 arrays or scalars and the results float64
arrays; NaN propagates; atan2 of infinities and sin/cos/tan beyond
|x| = 2**20 * pi / 2 (where the reduction by pi/2 loses bits) stay portable but
are not accurate.
"""

from __future__ import annotations

import numpy as np

# The coefficients a compiled copy of these kernels needs (the same bits) are
# public: EXPM1_TERMS, INV_LN2, LN2_HI, LN2_LO, SIGMOID_SATURATION, SIN, COS,
# INV_PIO2, PIO2_PARTS.

# expm1 on [-ln2/2, ln2/2]: Taylor terms 1/n!, n = 2 .. 14 (the remainder is
# below 1e-17 relative there).
EXPM1_TERMS = tuple(1.0 / np.prod(np.arange(1.0, n + 1)) for n in range(2, 15))
INV_LN2 = 1.44269504088896338700e00
LN2_HI = 6.93147180369123816490e-01  # ln 2's first 32 bits: k * LN2_HI is exact
LN2_LO = 1.90821492927058770002e-10
# tanh(x) rounds to +-1 beyond |x| = 19.06, sigmoid(x) to 0 or 1 beyond 745;
# clamping there keeps the exponents small.
_TANH_SATURATION = 22.0
SIGMOID_SATURATION = 800.0

# fdlibm s_atan.c: atan(x) = x - x^3 (odd polynomial) on |x| <= 7/16, after
# reducing through atan(0.5) or atan(1) (hi + lo parts).
_AT_EVEN = (
    3.33333333333329318027e-01,
    1.42857142725034663711e-01,
    9.09088713343650656196e-02,
    6.66107313738753120669e-02,
    4.97687799461593236017e-02,
    1.62858201153657823623e-02,
)
_AT_ODD = (
    -1.99999999998764832476e-01,
    -1.11111104054623557880e-01,
    -7.69187620504482999495e-02,
    -5.83357013379057348645e-02,
    -3.65315727442169155270e-02,
)
_ATAN_HALF_HI, _ATAN_HALF_LO = 4.63647609000806093515e-01, 2.26987774529616870924e-17
_ATAN_ONE_HI, _ATAN_ONE_LO = 7.85398163397448278999e-01, 3.06161699786838301793e-17
_PIO2_HI, _PIO2_LO = 1.57079632679489655800e00, 6.12323399573676603587e-17
_PI_HI, _PI_LO = 3.14159265358979311600e00, 1.22464679914735317720e-16

# fdlibm k_sin.c / k_cos.c: minimax polynomials on [-pi/4, pi/4].
SIN = (
    -1.66666666666666324348e-01,
    8.33333333332248946124e-03,
    -1.98412698298579493134e-04,
    2.75573137070700676789e-06,
    -2.50507602534068634195e-08,
    1.58969099521155010221e-10,
)
COS = (
    4.16666666666666019037e-02,
    -1.38888888888741095749e-03,
    2.48015872894767294178e-05,
    -2.75573143513906633035e-07,
    2.08757232129817482790e-09,
    -1.13596475577881948265e-11,
)
# fdlibm e_rem_pio2.c: pi/2 in three 33-bit parts and a tail; n * part is
# exact for |n| < 2**20.
INV_PIO2 = 6.36619772367581382433e-01
PIO2_PARTS = (
    (1.57079632673412561417e00, 6.07710050650619224932e-11),
    (6.07710050630396597660e-11, 2.02226624879595063154e-21),
    (2.02226624871116645580e-21, 8.47842766036889956997e-32),
)


def _horner(x: np.ndarray, coefficients: tuple[float, ...]) -> np.ndarray:
    """c0 + x (c1 + x (c2 + ...)), each step a separate multiply and add."""
    total = coefficients[-1] * x
    total += coefficients[-2]
    for c in reversed(coefficients[:-2]):
        total *= x
        total += c
    return total


def _exp_parts(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k, p) with exp(y) = 2**k (1 + p), p = expm1(r), |r| <= ln2 / 2, for finite y."""
    k = np.rint(y * INV_LN2)
    r = (y - k * LN2_HI) - k * LN2_LO
    return k, r + (r * r) * _horner(r, EXPM1_TERMS)


def _int_exponent(k: np.ndarray) -> np.ndarray:
    return np.where(np.isnan(k), 0.0, k).astype(np.int32)


def tanh(x) -> np.ndarray:
    """Hyperbolic tangent, expm1(2|x|) / (expm1(2|x|) + 2) with x's sign."""
    x = np.asarray(x, dtype=np.float64)
    k, p = _exp_parts(2.0 * np.minimum(np.abs(x), _TANH_SATURATION))
    scale = np.ldexp(1.0, _int_exponent(k))  # 2**k, exact
    # expm1 = 2**k (1 + p) - 1, the exact terms first
    e = np.where(k == 0.0, p, (scale - 1.0) + scale * p)
    return np.copysign(e / (e + 2.0), x)


def sigmoid(x) -> np.ndarray:
    """Logistic function 1 / (1 + exp(-x)), finite for any float input.

    With E = exp(|x|): 1 / (1 + E) for x < 0, 1 - 1 / (1 + E) for x >= 0 (no
    overflow, and small values keep their relative accuracy).
    """
    x = np.asarray(x, dtype=np.float64)
    k, p = _exp_parts(np.minimum(np.abs(x), SIGMOID_SATURATION))
    with np.errstate(over="ignore"):  # E = inf gives the right limit, 0
        lower = 1.0 / (1.0 + np.ldexp(1.0 + p, _int_exponent(k)))
    return np.where(x < 0.0, lower, 1.0 - lower)


def _atan_unit(t: np.ndarray) -> np.ndarray:
    """atan(t) for t in [0, 1] (fdlibm's reduction, its first two intervals)."""
    near_half = (t >= 0.4375) & (t < 0.6875)
    near_one = t >= 0.6875
    numerator = np.where(near_one, t - 1.0, np.where(near_half, 2.0 * t - 1.0, t))
    denominator = np.where(near_one, t + 1.0, np.where(near_half, 2.0 + t, 1.0))
    u = numerator / denominator
    z = u * u
    w = z * z
    series = z * _horner(w, _AT_EVEN) + w * _horner(w, _AT_ODD)
    hi = np.where(near_one, _ATAN_ONE_HI, _ATAN_HALF_HI)
    lo = np.where(near_one, _ATAN_ONE_LO, _ATAN_HALF_LO)
    return np.where(near_half | near_one, hi - ((u * series - lo) - u), u - u * series)


def atan2(y, x) -> np.ndarray:
    """The angle of the point (x, y) in (-pi, pi], as np.arctan2 (also for signed zeros)."""
    y = np.asarray(y, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    ay, ax = np.abs(y), np.abs(x)
    larger = np.maximum(ay, ax)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(larger == 0.0, 0.0, np.minimum(ay, ax) / larger)
    angle = _atan_unit(ratio)
    angle = np.where(ay > ax, _PIO2_HI - (angle - _PIO2_LO), angle)
    angle = np.where(np.signbit(x), _PI_HI - (angle - _PI_LO), angle)
    return np.copysign(angle, y)


def _reduce(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x = n pi/2 + (hi + lo), |hi + lo| <= pi/4; returns (n mod 4 as int64, hi, lo)."""
    n = np.rint(x * INV_PIO2)
    reduced = x
    tail = np.zeros_like(x)
    for part, part_tail in PIO2_PARTS:
        before = reduced
        product = n * part
        reduced = before - product
        tail = n * part_tail - ((before - reduced) - product)
    hi = reduced - tail
    lo = (reduced - hi) - tail
    return n.astype(np.int64) % 4, hi, lo


def _kernel_sin(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """sin(x + y) for |x + y| <= pi/4, y the tail of x (fdlibm __kernel_sin)."""
    z = x * x
    v = z * x
    r = _horner(z, SIN[1:])
    return x - ((z * (0.5 * y - v * r) - y) - v * SIN[0])


def _kernel_cos(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """cos(x + y) for |x + y| <= pi/4, y the tail of x (fdlibm __kernel_cos)."""
    z = x * x
    r = z * _horner(z, COS)
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


def sin_cos(x) -> tuple[np.ndarray, np.ndarray]:
    """(sin(x), cos(x)), sharing one argument reduction."""
    x = np.asarray(x, dtype=np.float64)
    quadrant, hi, lo = _reduce(x)
    s, c = _kernel_sin(hi, lo), _kernel_cos(hi, lo)
    odd = (quadrant & 1) == 1
    sine, cosine = np.where(odd, c, s), np.where(odd, s, c)
    sine = np.where(quadrant >= 2, -sine, sine)
    cosine = np.where((quadrant == 1) | (quadrant == 2), -cosine, cosine)
    return sine, cosine


def sin_cos_small(x) -> tuple[np.ndarray, np.ndarray]:
    """sin_cos(x), the same bits, quicker where every |x| rounds to the first
    quadrant (|x| * 2/pi <= 1/2: there the reduction leaves x as it is, with a
    zero tail, so the kernels alone give sin_cos's values); otherwise sin_cos.
    For arrays of small angles (the double pole's, lab/double_pole.py)."""
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0 or not np.rint(np.abs(x).max() * INV_PIO2) == 0.0:
        return sin_cos(x)
    # The reduction subtracts a signed 0 * pi/2 from x: -0.0 becomes +0.0
    # there, every other x stays, as it does here.
    x = x + 0.0
    return _kernel_sin(x, 0.0), _kernel_cos(x, 0.0)


def sin(x) -> np.ndarray:
    return sin_cos(x)[0]


def cos(x) -> np.ndarray:
    return sin_cos(x)[1]


def tan(x) -> np.ndarray:
    """sin(x) / cos(x) from the reduced argument's kernels (no cancellation near pi/2)."""
    x = np.asarray(x, dtype=np.float64)
    quadrant, hi, lo = _reduce(x)
    s, c = _kernel_sin(hi, lo), _kernel_cos(hi, lo)
    odd = (quadrant & 1) == 1
    with np.errstate(divide="ignore"):
        return np.where(odd, -c / s, s / c)
