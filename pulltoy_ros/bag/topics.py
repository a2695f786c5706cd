"""The graph's topics (relative names) and their types, as the bags record them."""

from __future__ import annotations

ROBOT_ODOM = 'robot/odom'
BALL_ODOM = 'ball/odom'
GOAL_POSE = 'goal/pose'
OWN_GOAL_POSE = 'own_goal/pose'
CLOCK = '/clock'
MARKERS = 'field/markers'
CMD_VEL = 'cmd_vel'
ANGLE = 'pulltoy/angle'
REWARD = 'learner/reward'
EPISODE = 'learner/episode'

GRAPH_TOPICS = {
    ROBOT_ODOM: 'nav_msgs/msg/Odometry',
    BALL_ODOM: 'nav_msgs/msg/Odometry',
    GOAL_POSE: 'geometry_msgs/msg/PoseStamped',
    OWN_GOAL_POSE: 'geometry_msgs/msg/PoseStamped',
    CLOCK: 'rosgraph_msgs/msg/Clock',
    MARKERS: 'visualization_msgs/msg/MarkerArray',
    CMD_VEL: 'geometry_msgs/msg/Twist',
    ANGLE: 'std_msgs/msg/Float64',
    REWARD: 'std_msgs/msg/Float64',
    EPISODE: 'diagnostic_msgs/msg/DiagnosticStatus',
}
LATCHED_TOPICS = (GOAL_POSE, OWN_GOAL_POSE)


def absolute(name: str, namespace: str = '/') -> str:
    """Return the fully qualified name of a graph topic in ``namespace``."""
    if name.startswith('/'):
        return name
    return namespace.rstrip('/') + '/' + name


def matches(recorded: str, wanted: str) -> bool:
    """Tell whether a recorded (absolute, maybe namespaced) topic is the graph's ``wanted``."""
    if wanted.startswith('/'):
        return recorded == wanted
    return recorded == wanted or recorded.endswith('/' + wanted)
