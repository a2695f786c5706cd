"""
The compiled core's own pieces against independent references, and its compile notice.

The physics and the learning built on these kernels are tested through the public API
(test_world, test_physics, test_discretize, test_tasks, test_qlearning, test_trainer);
here: the trigonometry the kernels replace (the half-turn series, angle bins by edge
directions, the Pulltoy law from a unit vector), that the trainer's fused step is the
World's step, and that a compilation is announced.
"""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numba
import numpy as np
from pulltoy_ros.core import compiled, geometry, kernels
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.control import pulltoy
from pulltoy_ros.core.episodes import Problem
from pulltoy_ros.core.qlearning import generators
from pulltoy_ros.core.robots import robot_config
from pulltoy_ros.core.trainer import TrainingWorlds
from pulltoy_ros.core.world import World
import pytest


def ulps(a: float, b: float) -> float:
    """Distance of a and b in units of the last place of the larger."""
    return abs(a - b) / math.ulp(max(abs(a), abs(b)))


def test_half_turn_series_is_within_an_ulp_of_libm_over_its_range():
    for angle in np.linspace(-kernels.SERIES_LIMIT, kernels.SERIES_LIMIT, 20001):
        cosine, sine = kernels.half_turn(angle)
        assert ulps(cosine, math.cos(angle)) <= 1, angle
        assert ulps(sine, math.sin(angle)) <= 1, angle


def test_half_turn_beyond_the_series_is_libm():
    assert kernels.half_turn(0.3) == (math.cos(0.3), math.sin(0.3))
    assert kernels.half_turn(0.0) == (1.0, 0.0)


def test_quaternion_yaws_are_libms_atan2_of_each_quaternion_bit_for_bit():
    # The bag analysis decodes yaws in batches, the learner one at a time: they must agree
    # on every CPU (numpy's arctan2 on arrays is an ulp off libm's now and then on AVX-512).
    rng = np.random.default_rng(7)
    yaws = np.concatenate([rng.uniform(-math.pi, math.pi, 20000), [math.pi, -math.pi, 0.0]])
    z, w = np.sin(0.5 * yaws), np.cos(0.5 * yaws)
    tilt = np.zeros_like(yaws)
    tilt[::2] = rng.normal(0.0, 1e-3, tilt[::2].shape)  # roll/pitch noise in half of them
    by_hand = [geometry.wrap_float(math.atan2(2.0 * (wi * zi + xi * yi),
                                              1.0 - 2.0 * (yi * yi + zi * zi)))
               for xi, yi, zi, wi in zip(tilt, tilt, z, w)]
    batch = geometry.quaternion_yaws(tilt, tilt, z, w)
    assert batch.tolist() == by_hand
    assert [geometry.quaternion_to_yaw(*q) for q in zip(tilt, tilt, z, w)] == by_hand
    assert math.isnan(geometry.quaternion_to_yaw(0.0, 0.0, math.nan, 1.0))
    assert geometry.quaternion_yaws([0.0], [0.0], [0.0], [-1.0]).tolist() == [0.0]


@settings(max_examples=300, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(1e-3, 10.0))
def test_angle_bin_of_a_vector_is_the_bin_of_its_angle(angle, length):
    x, y = length * math.cos(angle), length * math.sin(angle)
    exact = math.atan2(y, x)
    width = math.radians(30.0)
    expected = math.floor(exact / width + 0.5) % 12
    edge = (exact / width + 0.5) - round(exact / width + 0.5)
    if abs(edge) > 1e-9:  # on an edge, rounding decides either way
        assert kernels.angle_bin(x, y) == expected


def test_angle_bin_of_the_axes_and_of_exact_edges():
    axes = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, -0.0))
    assert [kernels.angle_bin(x, y) for x, y in axes] == [0, 3, 6, 9, 0]
    for k, degrees in enumerate(kernels.EDGE_DEGREES):
        x, y = kernels.EDGE_COS[k], kernels.EDGE_SIN[k]
        # An edge belongs to the bin counter-clockwise of it, on both sides of the axis.
        assert kernels.angle_bin(x, y) == k + 1, degrees
        assert kernels.angle_bin(x, -y) == (12 - k) % 12, -degrees


@settings(max_examples=200, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(0.1, 3.0))
def test_pulltoy_from_the_unit_vector_is_eq_1_2(phi, speed):
    right, left = kernels.pulltoy_wheels(math.cos(phi), math.sin(phi), speed)
    magnitude = abs(phi)
    taper = math.cos(magnitude) - math.sin(magnitude)
    outer, inner = (speed, speed * taper) if magnitude < math.pi / 2 else (
        -speed * taper, -speed)
    expected = (outer, inner) if phi >= 0 else (inner, outer)
    assert (right, left) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize('robot', ['vss', 'ideal'])
def test_the_trainers_fused_step_moves_the_worlds_as_world_step_does(robot):
    # Heading-relative actions give the same phi_f in every state: their wheels are
    # pulltoy(offset), so World.step on a copy must land on the same bits.
    args = LearnerArgs(task='ball', actions='even', init='zero', num_worlds=64, seed=3)
    problem = Problem.from_args(args, robot_config(robot))
    worlds = TrainingWorlds(problem, np.zeros(problem.table_shape), generators(3))
    copy = World(problem.world, args.num_worlds)
    episodes = 0
    for _ in range(60):
        copy.state[:] = worlds.world.state
        copy.scored[:] = worlds.world.scored
        offsets = problem.actions.offsets[worlds.ints[kernels.I_HELD_ACTION]]
        copy.step(*pulltoy(offsets, args.speed, args.gain))
        finished = worlds.step(episodes)
        restarted = worlds.ints[kernels.I_STEPS] == 0
        np.testing.assert_array_equal(worlds.world.state[:, ~restarted],
                                      copy.state[:, ~restarted])
        index = problem.observe(worlds.world.state).index
        np.testing.assert_array_equal(worlds.ints[kernels.I_INDEX], index)
        episodes += 0 if finished is None else len(finished[0])
    assert episodes > 0


def test_a_compilation_is_announced_with_its_time_and_a_loaded_kernel_is_silent():
    @numba.njit
    def fresh(x):
        return x + 1.0

    said: list[str] = []
    compiled.announce_compilation(said.append, lambda: fresh(1.0))
    assert len(said) == 2 and 'compiling' in said[0] and 'compiled' in said[1]
    assert said[1].endswith(' s')
    said.clear()
    compiled.announce_compilation(said.append, lambda: fresh(2.0))
    assert said == []
