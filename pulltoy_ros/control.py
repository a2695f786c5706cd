"""
Public home of the paper's control laws: ``pulltoy_ros.control.pulltoy`` and ``thruster``.

The implementation lives in the ROS-free core (:mod:`pulltoy_ros.core.control`).
"""

from pulltoy_ros.core.control import (  # noqa: F401
    limit_wheels, pulltoy, thruster, twist_to_wheels, wheels_to_twist)

__all__ = ['limit_wheels', 'pulltoy', 'thruster', 'twist_to_wheels', 'wheels_to_twist']
