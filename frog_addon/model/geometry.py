"""Small rigid-body geometry helpers: quaternions (w, x, y, z), rotations,
frames. Plain numpy; used by the MJCF writer, the presets and the adapters.

No BLAS: numpy's dot, matmul and linalg.norm of vectors call OpenBLAS, whose
kernel (and so the last bit of a 3-vector's dot product) is chosen by the CPU:
with AVX-512 (SkylakeX kernel) the exported model's positions differed in the
13th digit from every other kernel's, and the chaotic contacts turned that
into another evolution (docs/engine.md, "Portable floating point"). `dot`,
`norm` and `matvec` sum their products left to right with separate * and +,
which is what OpenBLAS's other kernels do for 3-vectors: the same bits on every
CPU, and the bits those kernels gave before.
"""

from __future__ import annotations

import math

import numpy as np


def dot(a, b) -> np.ndarray:
    """The dot product over the last axis, summed left to right (no BLAS)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    # From +0.0, as BLAS sums: a sum of -0.0 terms is +0.0, not "-0" in model.xml.
    total = np.zeros(np.broadcast_shapes(a.shape[:-1], b.shape[:-1]))
    for i in range(a.shape[-1]):
        total = total + a[..., i] * b[..., i]
    return total


def norm(vector) -> np.ndarray:
    """The Euclidean length over the last axis (no BLAS)."""
    return np.sqrt(dot(vector, vector))


def matvec(matrix, vector) -> np.ndarray:
    """matrix @ vector for one (N, M) matrix and an (M,) vector (no BLAS): each
    row's `dot`, all rows at once (the same operations, so the same bits)."""
    return dot(np.asarray(matrix, dtype=float), np.asarray(vector, dtype=float)[..., None, :])


def normalized(vector) -> np.ndarray:
    vector = np.asarray(vector, dtype=float)
    return vector / norm(vector)


def quat_multiply(a, b) -> np.ndarray:
    """Hamilton product a * b of (..., 4) quaternions (one pair, or many at once)."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_conjugate(q) -> np.ndarray:
    w, x, y, z = q
    return np.array([w, -x, -y, -z])


def quat_from_axis_angle(axis, angle_rad: float) -> np.ndarray:
    axis = normalized(axis)
    half = 0.5 * angle_rad
    return np.concatenate([[math.cos(half)], math.sin(half) * axis])


def canonical_quat(q) -> tuple[float, float, float, float]:
    """q and -q are the same rotation: the one with w >= 0, normalised."""
    q = normalized(q)
    if q[0] < 0:
        q = -q
    return tuple(float(x) for x in q)


def quat_to_matrix(q) -> np.ndarray:
    w, x, y, z = normalized(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotate(q, vector) -> np.ndarray:
    return matvec(quat_to_matrix(q), vector)


def rotate_each(quaternions, vector) -> np.ndarray:
    """`vector` (3,) rotated by each of the (F, 4) unit quaternions: (F, 3)."""
    w, xyz = quaternions[:, :1], quaternions[:, 1:]
    t = 2.0 * np.cross(xyz, vector)
    return vector + w * t + np.cross(xyz, t)


def to_local(frame_position, frame_quat, world_point) -> np.ndarray:
    """A world point in the coordinates of the frame (position, quaternion)."""
    return matvec(quat_to_matrix(frame_quat).T, np.asarray(world_point, float) - frame_position)


def to_local_each(frame_position, frame_quat, world_points) -> np.ndarray:
    """(P, 3) world points in the frame's coordinates: `to_local` of each, the
    frame's matrix made once (the same operations, so the same bits)."""
    offsets = np.asarray(world_points, float).reshape(-1, 3) - frame_position
    return dot(quat_to_matrix(frame_quat).T, offsets[:, None, :])


def quat_between_frames(parent_quat, child_quat) -> np.ndarray:
    """The child's orientation relative to the parent's."""
    return quat_multiply(quat_conjugate(normalized(parent_quat)), normalized(child_quat))


def mirror_point(point) -> tuple[float, float, float]:
    """Mirror through the sagittal plane y = 0."""
    x, y, z = point
    return (float(x), float(-y), float(z))


def mirror_axis(axis) -> tuple[float, float, float]:
    """Mirror a rotation axis (a pseudovector) through y = 0, so that equal
    angles on both sides give mirror-image motion."""
    x, y, z = axis
    return (float(-x), float(y), float(-z))


def mirror_quat(q) -> tuple[float, float, float, float]:
    """Mirror an orientation through y = 0 (keeping a right-handed frame whose
    y axis is flipped): the rotation's axis is mirrored as a pseudovector."""
    w, x, y, z = q
    return (float(w), float(-x), float(y), float(-z))
