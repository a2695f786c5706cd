"""
The lockstep graph replayed in-process: what a lockstep run must publish, step by step.

:func:`lockstep_reference` runs the core's :class:`~pulltoy_ros.core.agent.Agent` and
:class:`~pulltoy_ros.core.world.World` (N = 1) through the same conversion chain as the
three nodes (state -> Odometry -> state, angle -> Twist -> wheels, sim-time stamps, and a
reset that advances the clock one period), so a recorded or live lockstep run with the
same seeds and parameters must match it exactly.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pulltoy_ros.core.agent import Agent, EpisodeResult, Mode
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.control import angle_to_twist, twist_to_wheels
from pulltoy_ros.core.world import Placement, World, WorldConfig
from pulltoy_ros.msgs.convert import odometry_to_state, state_to_odometry


class Reference(NamedTuple):
    """What the graph publishes: every robot/odom pose, every angle, every episode."""

    poses: list[tuple[float, float, float, int]]   # x, y, (quaternion z), stamp_ns
    angles: list[float]
    episodes: list[EpisodeResult]
    agent: Agent


def lockstep_reference(args: LearnerArgs, episodes: int, sim_seed: int = 0,
                       config: WorldConfig | None = None, mode: Mode = Mode.TRAIN,
                       method: str = 'pulltoy', placement: Placement | None = None) -> Reference:
    """Run ``episodes`` episodes as sim_node + pulltoy_node + learner_node would."""
    config = config or WorldConfig()
    world = World(config)
    rng = np.random.default_rng(sim_seed)
    scenario = args.task.scenario
    agent = Agent(args, config, mode=mode)
    period_ns = round(config.control_period * 1e9)
    stamp = 0
    poses, angles, finished = [], [], []
    world.reset(rng, scenario, placement=placement)
    while len(finished) < episodes:
        robot, ball = state_to_odometry(world.state[:, 0], config, stamp)
        position = robot.pose.pose.position
        poses.append((position.x, position.y, robot.pose.pose.orientation.z, stamp))
        result = agent.step(odometry_to_state(robot, ball, config))
        stamp += period_ns
        if result.done:
            finished.append(agent.last_episode)
            world.reset(rng, scenario, placement=placement)
            continue
        angles.append(result.angle)
        linear, angular = angle_to_twist(result.angle, method, args.speed, args.gain,
                                         config.wheel_separation, config.max_wheel_speed)
        v_right, v_left = twist_to_wheels(linear, angular, config.wheel_separation)
        world.step(float(v_right), float(v_left))
    return Reference(poses, angles, finished, agent)
