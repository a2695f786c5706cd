"""
The field as a Foxglove 3D scene: ``SceneUpdate`` entities and ``FrameTransforms``.

Entities, all in frame ``field`` (REP 103, z up) and stamped with the state's sim time:

| id | what |
|---|---|
| ``field`` | the pitch (a flat green box) and its walls (white line strip) |
| ``goals`` | the opponent goal mouth on +x (yellow) and the own goal on -x (blue) |
| ``robot`` | a box of ``robot_size`` with a white arrow along its heading |
| ``ball`` | an orange sphere of ``ball_radius`` |
| ``command`` | the commanded Pulltoy direction: a magenta arrow from the centre of the |
|  | front edge, at ``phi_f`` (``pulltoy/angle``) from the heading |
| ``paths`` | the robot's (blue) and the ball's (orange) positions, last ``path_length`` s |

Every update carries every entity, so a client that clears its panels (a seek on a bag's
timeline) gets the whole scene back with the next one. The transforms are ``field`` ->
``robot`` and ``field`` -> ``ball``, for following the robot in the 3D panel.
"""

from __future__ import annotations

from collections import deque
import math

from foxglove.messages import (
    ArrowPrimitive, Color, CubePrimitive, FrameTransform, FrameTransforms, LinePrimitive,
    LinePrimitiveLineType, Point3, Pose, Quaternion, SceneEntity, SceneUpdate,
    SpherePrimitive, Timestamp, Vector3)

from pulltoy_ros.core.geometry import quaternion_to_yaw, yaw_to_quaternion
from pulltoy_ros.core.world import WorldConfig

FIELD_FRAME = 'field'
ROBOT_FRAME = 'robot'
BALL_FRAME = 'ball'
ROBOT_HEIGHT = 0.05        # m, drawn height of the robot box
LINE_WIDTH = 0.01          # m
COMMAND_LENGTH = 0.15      # m, length of the commanded-direction arrow
MAX_PATH_POINTS = 120      # points drawn per path; older states are thinned out
# A robot moving further than this in one state cannot have driven there: a new episode.
EPISODE_JUMP = 0.1         # m

GREEN = Color(r=0.13, g=0.42, b=0.2, a=1.0)
WHITE = Color(r=1.0, g=1.0, b=1.0, a=1.0)
YELLOW = Color(r=1.0, g=0.8, b=0.0, a=1.0)
BLUE = Color(r=0.1, g=0.4, b=1.0, a=1.0)
ORANGE = Color(r=1.0, g=0.4, b=0.0, a=1.0)
MAGENTA = Color(r=0.9, g=0.1, b=0.9, a=1.0)
ROBOT_PATH_COLOR = Color(r=0.3, g=0.6, b=1.0, a=0.9)
BALL_PATH_COLOR = Color(r=1.0, g=0.6, b=0.2, a=0.9)


def timestamp(stamp_ns: int) -> Timestamp:
    """Return the Foxglove Timestamp of int nanoseconds."""
    return Timestamp(stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)


def _pose(x: float, y: float, z: float = 0.0, yaw: float = 0.0) -> Pose:
    qx, qy, qz, qw = yaw_to_quaternion(yaw)
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


def _line(points: list[tuple[float, float]], color: Color, thickness: float = LINE_WIDTH,
          kind: LinePrimitiveLineType = LinePrimitiveLineType.LineStrip) -> LinePrimitive:
    return LinePrimitive(type=kind, pose=_pose(0.0, 0.0), thickness=thickness, color=color,
                         points=[Point3(x=x, y=y, z=0.002) for x, y in points])


def _arrow(x: float, y: float, yaw: float, length: float, color: Color,
           z: float = 0.0) -> ArrowPrimitive:
    return ArrowPrimitive(pose=_pose(x, y, z, yaw), shaft_length=0.7 * length,
                          shaft_diameter=0.08 * length, head_length=0.3 * length,
                          head_diameter=0.2 * length, color=color)


class SceneBuilder:
    """
    Keep the latest robot, ball and command, and the recent paths; build the scene.

    Feed it with :meth:`robot`, :meth:`ball` and :meth:`command` (values as the graph's
    messages carry them); :meth:`new_episode` clears the paths (also done on its own
    when the robot jumps further than it can drive in one state).
    """

    def __init__(self, config: WorldConfig, path_length: float = 3.0):
        self.config = config
        self.path_states = max(1, round(path_length / config.control_period))
        # (the state's stamp, x, y): an episode's end forgets the states up to its last
        self.robot_path: deque[tuple[int, float, float]] = deque(maxlen=self.path_states)
        self.ball_path: deque[tuple[int, float, float]] = deque(maxlen=self.path_states)
        self.robot_pose: tuple[float, float, float] | None = None  # x, y, yaw
        self.ball_position: tuple[float, float] | None = None
        self.angle: float | None = None
        self.stamp_ns = 0

    def new_episode(self, last_state_ns: int | None = None) -> None:
        """
        Start the paths over; with ``last_state_ns``, keep the states stamped after it.

        ``learner/episode`` names its episode's last state, and the next episode's first
        states (another writer's) may have come before it.
        """
        for path in (self.robot_path, self.ball_path):
            if last_state_ns is None:
                path.clear()
            else:
                while path and path[0][0] <= last_state_ns:
                    path.popleft()
        self.angle = None

    def robot(self, stamp_ns: int, x: float, y: float, qx: float, qy: float, qz: float,
              qw: float, state_ns: int | None = None) -> bool:
        """
        Take a robot pose at ``stamp_ns``; False (and nothing kept) if a value is not finite.

        ``state_ns``: the message's own stamp where ``stamp_ns`` is a bag's log time.
        """
        if not all(map(math.isfinite, (x, y, qx, qy, qz, qw))):
            return False
        if self.robot_pose is not None and math.hypot(
                x - self.robot_pose[0], y - self.robot_pose[1]) > EPISODE_JUMP:
            self.new_episode()
        self.robot_pose = (x, y, quaternion_to_yaw(qx, qy, qz, qw))
        self.robot_path.append((stamp_ns if state_ns is None else state_ns, x, y))
        self.stamp_ns = max(self.stamp_ns, stamp_ns)
        return True

    def ball(self, stamp_ns: int, x: float, y: float, state_ns: int | None = None) -> bool:
        """Take a ball position as :meth:`robot` takes a pose."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return False
        self.ball_position = (x, y)
        self.ball_path.append((stamp_ns if state_ns is None else state_ns, x, y))
        self.stamp_ns = max(self.stamp_ns, stamp_ns)
        return True

    def command(self, angle: float) -> None:
        """Take ``phi_f`` of eq. (1.2): radians from the heading, positive to the left."""
        self.angle = angle if math.isfinite(angle) else None

    # -- output -------------------------------------------------------------------------

    def _entity(self, entity_id: str, stamp: Timestamp, **primitives) -> SceneEntity:
        return SceneEntity(timestamp=stamp, frame_id=FIELD_FRAME, id=entity_id, **primitives)

    def _field(self, stamp: Timestamp) -> list[SceneEntity]:
        c = self.config
        hx, hy, hg = c.half_length, c.half_width, c.goal_width / 2
        ground = CubePrimitive(pose=_pose(0.0, 0.0, -0.001),
                               size=Vector3(x=2 * hx, y=2 * hy, z=0.002), color=GREEN)
        walls = _line([(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy)], WHITE)
        goals = [_line([(x, -hg), (x, hg)], color, 3 * LINE_WIDTH)
                 for x, color in ((hx, YELLOW), (-hx, BLUE))]
        return [self._entity('field', stamp, cubes=[ground], lines=[walls]),
                self._entity('goals', stamp, lines=goals)]

    def _thinned(self, path: deque[tuple[int, float, float]]) -> list[tuple[float, float]]:
        points = [(x, y) for _, x, y in path]
        step = -(-len(points) // MAX_PATH_POINTS)  # ceil: at most MAX_PATH_POINTS drawn
        return points[::-1][::step][::-1] if step > 1 else points

    def scene(self) -> SceneUpdate:
        """Return the whole scene at the latest state."""
        stamp = timestamp(self.stamp_ns)
        entities = self._field(stamp)
        c = self.config
        if self.robot_pose is not None:
            x, y, yaw = self.robot_pose
            body = CubePrimitive(pose=_pose(x, y, ROBOT_HEIGHT / 2, yaw), color=BLUE,
                                 size=Vector3(x=c.robot_size, y=c.robot_size, z=ROBOT_HEIGHT))
            heading = _arrow(x, y, yaw, c.robot_size, WHITE, ROBOT_HEIGHT + 0.005)
            entities.append(self._entity('robot', stamp, cubes=[body], arrows=[heading]))
            if self.angle is not None:
                front_x = x + c.robot_half_size * math.cos(yaw)
                front_y = y + c.robot_half_size * math.sin(yaw)
                arrow = _arrow(front_x, front_y, yaw + self.angle, COMMAND_LENGTH, MAGENTA,
                               ROBOT_HEIGHT / 2)
                entities.append(self._entity('command', stamp, arrows=[arrow]))
        if self.ball_position is not None:
            bx, by = self.ball_position
            diameter = 2 * c.ball_radius
            entities.append(self._entity('ball', stamp, spheres=[SpherePrimitive(
                pose=_pose(bx, by, c.ball_radius), color=ORANGE,
                size=Vector3(x=diameter, y=diameter, z=diameter))]))
        paths = [_line(self._thinned(path), color, LINE_WIDTH / 2)
                 for path, color in ((self.robot_path, ROBOT_PATH_COLOR),
                                     (self.ball_path, BALL_PATH_COLOR)) if len(path) > 1]
        if paths:
            entities.append(self._entity('paths', stamp, lines=paths))
        return SceneUpdate(entities=entities)

    def transforms(self) -> FrameTransforms:
        """Return ``field`` -> ``robot`` and ``field`` -> ``ball`` at the latest state."""
        stamp = timestamp(self.stamp_ns)
        transforms = []
        for child, pose in ((ROBOT_FRAME, self.robot_pose),
                            (BALL_FRAME, self.ball_position and (*self.ball_position, 0.0))):
            if pose is None:
                continue
            qx, qy, qz, qw = yaw_to_quaternion(pose[2])
            transforms.append(FrameTransform(
                timestamp=stamp, parent_frame_id=FIELD_FRAME, child_frame_id=child,
                translation=Vector3(x=pose[0], y=pose[1], z=0.0),
                rotation=Quaternion(x=qx, y=qy, z=qz, w=qw)))
        return FrameTransforms(transforms=transforms)
