"""Planar geometry helpers on numpy arrays (radians, metres, REP 103 axes)."""

from __future__ import annotations

import math

import numpy as np

from pulltoy_ros.core import kernels


TWO_PI = 2.0 * np.pi


def wrap_angle(angle):
    """Wrap angles to (-pi, pi], so that +pi keeps its sign as in eq. (1.2)."""
    angle = np.asarray(angle, dtype=float)
    if angle.ndim == 0 and math.isfinite(angle):
        return np.float64(wrap_float(float(angle)))
    return _wrap(angle, np.floor, np.minimum)


def wrap_float(angle: float) -> float:
    """
    :func:`wrap_angle` of one finite float, as a float.

    The same IEEE operations on Python floats, ~10x cheaper than numpy calls on a 0-d
    array: the nodes wrap a few angles every step.
    """
    return _wrap(angle, math.floor, min)


def _wrap(angle, floor, minimum):
    # floor is several times cheaper than % on large batches.
    wrapped = angle + TWO_PI * floor((np.pi - angle) * (1.0 / TWO_PI))
    # Rounding can land one ulp above pi for inputs just above -pi; that is pi.
    return minimum(wrapped, np.pi)


def bearing(x, y, yaw, target_x, target_y):
    """Angle of the target seen from (x, y), relative to the heading ``yaw``; CCW positive."""
    return wrap_angle(np.arctan2(target_y - y, target_x - x) - yaw)


def yaw_to_quaternion(yaw) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a rotation by ``yaw`` about z."""
    half = 0.5 * float(yaw)
    return 0.0, 0.0, math.sin(half), math.cos(half)


def quaternion_to_yaw(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rotation about z, radians in (-pi, pi]) of a quaternion; roll and pitch ignored."""
    return kernels.quaternion_yaw(float(x), float(y), float(z), float(w))


def quaternion_yaws(x, y, z, w) -> np.ndarray:
    """
    :func:`quaternion_to_yaw` of arrays of quaternion components, bit for bit.

    One compiled loop over libm's atan2: numpy's own ``arctan2`` on arrays takes SIMD
    routines on some CPUs (AVX-512), an ulp away from libm's now and then.
    """
    x, y, z, w = (np.ascontiguousarray(c, dtype=float) for c in (x, y, z, w))
    out = np.empty(x.shape)
    kernels.quaternion_yaws(x.ravel(), y.ravel(), z.ravel(), w.ravel(), out.reshape(-1))
    return out
