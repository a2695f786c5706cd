"""
pulltoy_node: the paper's motor controller, ``pulltoy/angle`` (Float64) to ``cmd_vel``.

The angle is phi_f of eq. (1.2) for ``method: pulltoy`` (from the front edge to the
target, positive to the left) or omega of eq. (1.1) for ``method: thruster``. The wheel
speeds of the law are scaled to ``max_wheel_speed`` (ratio kept) and sent as a Twist:
``linear.x = (V_r + V_l)/2``, ``angular.z = (V_r - V_l)/L``. A NaN/inf angle stops the
robot (a zero Twist, so a lockstep loop keeps turning) with a throttled warning; so does
an angle beyond +-2 pi (huge values are no angle: wrapping them would give noise).
``wheel_separation`` and ``max_wheel_speed`` default to those of ``robot``. Both topics are
taken and sent as serialized bytes (:mod:`pulltoy_ros.msgs.cdr`): it runs every lockstep
step, and rclpy's message objects cost more than the law.
"""

from __future__ import annotations

from geometry_msgs.msg import Twist
from pulltoy_ros.core.control import angle_to_twist
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.world import WorldConfig
from pulltoy_ros.msgs import cdr
from pulltoy_ros.msgs.cdr_kernels import AngleTwister
from pulltoy_ros.msgs.errors import MessageError
from pulltoy_ros.nodes.base import (
    HeldPublisher, main_of, non_negative_finite, one_of, Param, ParameterNode, positive_finite,
    robot_parameter, STREAM_QOS, WARN_PERIOD)
from std_msgs.msg import Float64

DEFAULTS = WorldConfig()


def refused(data: bytes) -> str:
    """Describe a refused message for the warning: its angle, or why it holds none."""
    try:
        return repr(cdr.decode_float64(data))
    except MessageError:
        return f'({len(data)} bytes, not a Float64)'


class PulltoyNode(ParameterNode):
    """Angle in, Twist out; see the module docstring."""

    PARAMETERS = {
        'method': Param('pulltoy', 'control law: pulltoy (eq. 1.2) or thruster (eq. 1.1)',
                        one_of('pulltoy', 'thruster')),
        'speed': Param(1.0, 'V_c, m/s (the learner seeds its table with the same)',
                       non_negative_finite),
        'gain': Param(1.0, 'A', non_negative_finite),
        'robot': robot_parameter(),  # before the two below: their defaults are its
        'wheel_separation': Param(DEFAULTS.wheel_separation, 'L, m', positive_finite),
        'max_wheel_speed': Param(DEFAULTS.max_wheel_speed, 'm/s', positive_finite),
    }

    def __init__(self, **kwargs):
        super().__init__('pulltoy_node', **kwargs)
        self.twister = AngleTwister()
        self.apply(set(self.PARAMETERS))
        self.cmd_pub = HeldPublisher(self, Twist, 'cmd_vel')
        self.angle_sub = self.create_subscription(Float64, 'pulltoy/angle', self.on_angle,
                                                  STREAM_QOS, raw=True)

    def apply(self, names: set[str]) -> None:
        values = self.values
        # What AngleTwister.twist_of takes after the angle, as floats: one type for numba.
        self.law = (values['method'] == 'thruster', *(float(values[name]) for name in (
            'speed', 'gain', 'wheel_separation', 'max_wheel_speed')))

    def on_angle(self, data: bytes) -> None:
        twist = self.twister.twist_of(data, *self.law)  # a usable angle: one compiled call
        if twist is not None:
            self.cmd_pub.publish(twist)
            return
        values = self.values
        try:
            angle = cdr.decode_float64(data)
            twist = angle_to_twist(angle, values['method'], values['speed'], values['gain'],
                                   values['wheel_separation'], values['max_wheel_speed'])
        except (ConfigError, MessageError) as error:
            self.get_logger().warning(f'robot stopped: pulltoy/angle {refused(data)} refused: '
                                      f'{error}', throttle_duration_sec=WARN_PERIOD)
            twist = (0.0, 0.0)
        self.cmd_pub.publish(cdr.encode_twist(*twist))


main = main_of(PulltoyNode)

if __name__ == '__main__':
    main()
