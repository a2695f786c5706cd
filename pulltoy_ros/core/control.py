"""
The paper's two motor-control laws and the wheel/twist conversions.

Wheel speeds are in m/s, angles in radians, counter-clockwise positive (REP 103): a
positive angle means the target is on the robot's left, and ``v_right > v_left`` turns
the robot left. Every function takes numpy arrays (or scalars) and broadcasts.

Non-finite input raises :class:`~pulltoy_ros.core.errors.ConfigError` (a ``ValueError``)
naming the argument, so a NaN never reaches the world state. :func:`angle_to_twist` is
what pulltoy_node applies to each angle: the law, the limit and the twist in one compiled
call on floats (the array functions cost a few numpy calls each, several times the law).
"""

from __future__ import annotations

import math

import numpy as np

from pulltoy_ros.core import kernels
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.geometry import wrap_angle

MAX_ANGLE = 2.0 * math.pi  # rad; an angle from the front edge is within (-pi, pi]


def require_finite(name: str, value) -> float | np.ndarray:
    """
    Return ``value`` as a float (one number) or a float array; raise naming ``name`` on NaN/inf.

    One number stays a Python float: the nodes check a few every step, and math on floats
    is about 10x cheaper than numpy on 0-d arrays (the same IEEE operations).
    """
    if isinstance(value, (float, int)):
        number = float(value)
        if not math.isfinite(number):
            raise ConfigError(f'{name} must be finite, got {number}')
        return number
    array = np.asarray(value, dtype=float)
    if not np.isfinite(array).all():
        bad = array if array.ndim == 0 else array[~np.isfinite(array)][:3]
        raise ConfigError(f'{name} must be finite, got {bad}')
    return array


def pulltoy(phi_f, v_c, gain):
    """
    Pulltoy law, eq. (1.2): wheel speeds that pull the robot by its front edge.

    ``phi_f`` is the angle from the robot's front edge to the target, wrapped to
    (-pi, pi]. For 0 <= phi_f < pi/2: ``V_r = A V_c``, ``V_l = A V_c (cos phi_f -
    sin phi_f)``; for pi/2 <= phi_f <= pi: ``V_r = -A V_c (cos phi_f - sin phi_f)``,
    ``V_l = -A V_c``; a negative phi_f swaps right and left. The law is continuous at
    +-pi/2 (both give a turn on the spot) and turns on the spot towards the target at pi.

    The law itself is :func:`pulltoy_ros.core.kernels.pulltoy_wheels` on (cos phi_f,
    sin phi_f), the form the trainer applies to its unit vectors. Returns
    ``(v_right, v_left)`` before any wheel-speed limit, shaped as the broadcast inputs.
    """
    phi = wrap_angle(require_finite('phi_f', phi_f))
    speed = require_finite('gain', gain) * require_finite('v_c', v_c)
    if phi.ndim == 0 and np.ndim(speed) == 0:
        # One angle (pulltoy_node's case): the kernel on floats, without numpy's broadcasting.
        right, left = kernels.pulltoy_angle(float(phi), float(speed))
        return np.array(right), np.array(left)
    phi, speed = np.broadcast_arrays(phi, speed)
    right = np.empty(phi.shape)
    left = np.empty(phi.shape)
    # Copies: a view from broadcast_arrays would reach numba as another (read-only) type.
    kernels.pulltoy_batch(np.array(phi).ravel(), np.array(speed).ravel(), right.reshape(-1),
                          left.reshape(-1))
    return right, left


def thruster(omega, v_c, gain, wheel_base):
    """
    Thruster law, eq. (1.1): ``V_r = V_c + A omega L``, ``V_l = V_c - A omega L``.

    ``omega`` is the angle from the robot to the target (radians), ``wheel_base`` is L.
    Returns ``(v_right, v_left)`` before any wheel-speed limit.
    """
    turn = (require_finite('gain', gain) * require_finite('omega', omega)
            * require_finite('wheel_base', wheel_base))
    forward = require_finite('v_c', v_c)
    return forward + turn, forward - turn


def limit_wheels(v_right, v_left, max_speed):
    """
    Scale both wheels by the same factor so that neither exceeds ``max_speed``.

    Scaling (not clipping) keeps the ratio of the two speeds, hence the curvature of the
    path the law asked for; only the pace along it drops.
    """
    v_right = np.asarray(v_right, dtype=float)
    v_left = np.asarray(v_left, dtype=float)
    scale = np.maximum(1.0, np.maximum(np.abs(v_right), np.abs(v_left)) / max_speed)
    return v_right / scale, v_left / scale


def wheels_to_twist(v_right, v_left, wheel_separation):
    """
    Body twist of a differential drive: ``v = (V_r + V_l)/2``, ``w = (V_r - V_l)/L``.

    Floats give floats (the sim's case, every step), arrays arrays.
    """
    return (v_right + v_left) / 2.0, (v_right - v_left) / wheel_separation


def twist_to_wheels(linear, angular, wheel_separation):
    """Inverse of :func:`wheels_to_twist`: ``V_r,l = v +- w L / 2`` (floats give floats)."""
    linear = require_finite('linear velocity', linear)
    half_turn = require_finite('angular velocity', angular) * wheel_separation / 2.0
    return linear + half_turn, linear - half_turn


def angle_to_twist(angle: float, method: str, speed: float, gain: float,
                   wheel_separation: float, max_wheel_speed: float) -> tuple[float, float]:
    """
    ``(linear.x, angular.z)`` of the law ``method`` (pulltoy or thruster) at ``angle``.

    :func:`pulltoy` (or :func:`thruster`), :func:`limit_wheels` and
    :func:`wheels_to_twist` on one angle. ConfigError for a NaN/inf angle or one beyond
    +-2 pi (huge values are no angle: wrapping them would give noise).
    """
    if abs(angle) > MAX_ANGLE:  # inf too; NaN fails every comparison
        raise ConfigError(f'{angle!r} rad is beyond +-2 pi')
    if math.isnan(angle):
        raise ConfigError(f'the angle must be finite, got {angle!r}')
    return kernels.angle_command(float(angle), method == 'thruster', float(speed), float(gain),
                                 float(wheel_separation), float(max_wheel_speed))
