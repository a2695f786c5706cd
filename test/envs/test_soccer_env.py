"""The environments against the trainer, against themselves and against bad input."""

from __future__ import annotations

import math

import gymnasium
from gymnasium.error import ResetNeeded
import numpy as np
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.episodes import EpisodeTracker, Problem
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.robots import DEFAULT_ROBOT, robot_config, ROBOTS
from pulltoy_ros.core.world import World
from pulltoy_ros.envs import ENV_IDS, PulltoyEnv, PulltoyVectorEnv
import pytest

TASKS = list(ENV_IDS.values())
CONTROLS = [{'action': 'discrete'}, {'action': 'discrete', 'action_set': 'even'},
            {'action': 'angle'}, {'action': 'wheels'}]


def rollout(env: gymnasium.Env, seed: int, steps: int) -> list[tuple]:
    """(observation, reward, terminated, truncated, info) of every step, resets included."""
    env.action_space.seed(seed)
    observation, info = env.reset(seed=seed)
    log = [(observation, 0.0, False, False, info)]
    for _ in range(steps):
        observation, reward, terminated, truncated, info = env.step(env.action_space.sample())
        log.append((observation, reward, terminated, truncated, info))
        if terminated or truncated:
            log.append(env.reset())
    return log


@pytest.mark.parametrize('task', TASKS)
def test_the_same_seed_gives_the_same_episodes_and_another_seed_others(task):
    first, second, other = (rollout(PulltoyEnv(task), seed, 300) for seed in (3, 3, 4))
    for step, (a, b) in enumerate(zip(first, second)):
        np.testing.assert_array_equal(a[0], b[0], err_msg=f'step {step}')
        assert a[1:] == b[1:], f'step {step}'
    assert len(first) == len(second)
    assert not np.array_equal(first[0][0], other[0][0])


@pytest.mark.parametrize('controls', CONTROLS, ids=lambda c: '-'.join(c.values()))
@pytest.mark.parametrize('task', TASKS)
def test_reward_and_episode_end_are_the_trainers_on_the_same_trajectory(task, controls):
    env = PulltoyEnv(task, **controls)
    args = LearnerArgs(task=task, actions=controls.get('action_set') or 'uneven')
    problem = Problem.from_args(args, robot_config(DEFAULT_ROBOT))
    world = World(problem.world, 1)
    tracker = EpisodeTracker(problem, 1)
    env.action_space.seed(1)
    for episode in range(3):
        env.reset(seed=10 + episode)
        world.place(np.array([0]), env.world_state[:, None])
        tracker.start()
        for step in range(problem.time_limit_steps):
            action = env.action_space.sample()
            if controls['action'] == 'discrete':
                wheels = problem.action_wheels(np.array([action]), world)
            elif controls['action'] == 'angle':
                wheels = problem.wheels(np.float64(action[0]) * math.pi)
            else:
                wheels = action.astype(float) * problem.world.max_wheel_speed
            world.step(*wheels)
            obs = problem.observe(world.state)
            expected = tracker.advance(obs, world.state)
            _, reward, terminated, truncated, info = env.step(action)
            where = f'episode {episode} step {step}'
            np.testing.assert_array_equal(env.world_state, world.state[:, 0], where)
            assert reward == expected.reward[0], where
            assert (terminated, truncated) == (expected.terminated[0], expected.truncated[0])
            assert info['success'] == expected.success[0], where
            assert info['state_index'] == obs.index[0], where
            if terminated or truncated:
                break
        assert terminated or truncated, f'episode {episode} did not end in the time limit'
        assert truncated == (step + 1 == problem.time_limit_steps and not terminated)


@pytest.mark.parametrize('task, options', [
    *((task, {}) for task in TASKS), ('ball', {'observation': 'paper', 'action': 'wheels'}),
    ('offense', {'action': 'angle', 'observation': 'paper'})])
def test_n_vector_worlds_equal_n_single_envs_from_the_same_seeds_bit_for_bit(task, options):
    n, seed = 4, 21
    vector = PulltoyVectorEnv(n, task, **options)
    singles = [PulltoyEnv(task, **options) for _ in range(n)]
    vector.action_space.seed(0)
    observations, infos = vector.reset(seed=seed)
    for world, env in enumerate(singles):
        observation, info = env.reset(seed=seed + world)
        np.testing.assert_array_equal(observations[world], observation)
        assert infos['state_index'][world] == info['state_index']
    ended = np.zeros(n, dtype=bool)
    resets = 0
    for step in range(500 if task == 'ball_to_goal' else 300):
        actions = vector.action_space.sample()
        observations, rewards, terminated, truncated, infos = vector.step(actions)
        for world, env in enumerate(singles):
            where = f'step {step} world {world}'
            if ended[world]:  # next-step autoreset: the single env is reset here
                observation, info = env.reset()
                expected = (observation, 0.0, False, False)
                resets += 1
            else:
                *expected, info = env.step(actions[world])
                assert infos['success'][world] == info['success'], where
            np.testing.assert_array_equal(observations[world], expected[0], err_msg=where)
            assert (rewards[world], terminated[world], truncated[world]) == tuple(expected[1:])
            assert infos['state_index'][world] == info['state_index'], where
            if task == 'ball_to_goal':
                assert infos['caught_before'][world] == info['caught_before'], where
        ended = terminated | truncated
    assert resets >= n, 'too few episodes ended to test the autoreset'


@pytest.mark.parametrize('env_id, task', ENV_IDS.items())
def test_observations_stay_in_the_space_and_truncation_comes_at_the_time_limit(env_id, task):
    envs = gymnasium.make_vec(env_id, num_envs=128, vectorization_mode='vector_entry_point',
                              action='wheels')
    limit = round(LearnerArgs(task=task).task.time_limit / (1 / 40))
    envs.action_space.seed(2)
    observations, _ = envs.reset(seed=2)
    steps = np.zeros(envs.num_envs, dtype=int)
    truncations = 0
    for step in range(2 * limit + 1):
        assert observations in envs.observation_space, f'step {step}'
        observations, _, terminated, truncated, _ = envs.step(envs.action_space.sample())
        steps += 1
        assert (steps[truncated] == limit).all() and not (terminated & truncated).any()
        assert (steps[terminated] <= limit).all()
        truncations += truncated.sum()
        steps[terminated | truncated] = -1  # the next step starts the episode at 0
    assert truncations > 0


@pytest.mark.parametrize('robot', ROBOTS)
def test_the_robot_profile_sets_the_world_the_bounds_and_the_frame_rate(robot):
    config = robot_config(robot)
    env = gymnasium.make('pulltoy_ros/Ball-v0', robot=robot, action='wheels')
    vector = gymnasium.make_vec('pulltoy_ros/Ball-v0', num_envs=2, robot=robot)
    assert env.unwrapped.world_config is config and vector.unwrapped.world_config is config
    assert env.observation_space.high[3] == pytest.approx(config.max_wheel_speed)
    assert env.metadata['render_fps'] == pytest.approx(1 / config.control_period)
    env.reset(seed=1)
    env.step(np.ones(2, dtype=np.float32))
    first_speed = env.unwrapped.world_state[3]
    assert 0 < first_speed <= config.max_wheel_speed
    if config.instant_wheels:
        assert first_speed == config.max_wheel_speed
    else:  # grip-limited: one period's worth of acceleration at most
        assert first_speed <= config.max_wheel_accel * config.control_period + 1e-12


def test_single_env_frames_show_the_field_follow_the_robot_and_save_as_a_video(tmp_path):
    from PIL import Image  # matplotlib's own dependency

    env = gymnasium.make('pulltoy_ros/Ball-v0', render_mode='rgb_array', action='wheels')
    assert env.metadata['render_fps'] == 40
    env.reset(seed=0)
    frames = [env.render()]
    for _ in range(20):
        env.step(np.array([1.0, 0.6], dtype=np.float32))
        frames.append(env.render())
    first, moved = frames[0], frames[-1]
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert moved.shape == first.shape and (moved != first).any()
    assert len(np.unique(first.reshape(-1, 3), axis=0)) >= 5  # field, lines, goals, robot, ball
    env.close()
    images = [Image.fromarray(frame) for frame in frames]
    images[0].save(tmp_path / 'episode.gif', save_all=True, append_images=images[1:],
                   duration=1000 // env.metadata['render_fps'])
    with Image.open(tmp_path / 'episode.gif') as video:
        assert video.n_frames >= 2 and video.size == (first.shape[1], first.shape[0])


@pytest.mark.parametrize('arguments, message', [
    ({'task': 'penalty'}, "unknown task 'penalty'; choose one of ball, ball_to_goal"),
    ({'action_set': 'coarse'}, "unknown action set 'coarse'; choose one of uneven, even"),
    ({'robot': 'nao'}, "unknown robot 'nao'; choose one of"),
    ({'observation': 'pixels'}, "unknown observation 'pixels'; choose one of state, paper"),
    ({'action': 'torque'}, "unknown action 'torque'; choose one of discrete, angle, wheels"),
    ({'action': 'angle', 'action_set': 'even'}, "action_set applies to action='discrete'"),
    ({'render_mode': 'human'}, "unknown render_mode 'human'; choose one of rgb_array"),
])
def test_bad_options_are_refused_by_name(arguments, message):
    with pytest.raises(ConfigError, match=message):
        PulltoyEnv(**arguments)
    if 'render_mode' not in arguments:
        with pytest.raises(ConfigError, match=message):
            PulltoyVectorEnv(2, **arguments)


def test_bad_actions_and_calls_are_refused_before_the_world_moves():
    env = PulltoyEnv('ball', action='wheels')
    with pytest.raises(ResetNeeded):
        env.step(np.zeros(2, dtype=np.float32))
    env.reset(seed=0)
    before = env.world_state
    with pytest.raises(ConfigError, match='v_right command must be finite'):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ConfigError, match=r'wheels actions must have shape \(1, 2\)'):
        env.step(np.zeros(3))
    discrete = PulltoyEnv('ball')
    discrete.reset(seed=0)
    for action, message in ((8, r'in 0\.\.7 \(uneven set\)'), (-1, r'in 0\.\.7'),
                            (1.0, 'must be 1 integers')):
        with pytest.raises(ConfigError, match=message):
            discrete.step(action)
    np.testing.assert_array_equal(env.world_state, before)
    with pytest.raises(ConfigError, match=r"reset takes no options, got \['placement'\]"):
        env.reset(options={'placement': None})
    vector = PulltoyVectorEnv(3)
    with pytest.raises(ConfigError, match=r'one seed per world \(3\), got 2'):
        vector.reset(seed=[1, 2])
    with pytest.raises(ConfigError, match='does not render'):
        PulltoyVectorEnv(2, render_mode='rgb_array')


def test_a_finished_episode_must_be_reset_before_the_next_step():
    env = PulltoyEnv('ball', action='angle')
    env.reset(seed=5)
    for _ in range(200):
        *_, terminated, truncated, _ = env.step(np.zeros(1, dtype=np.float32))
        if terminated or truncated:
            break
    with pytest.raises(ResetNeeded, match='call reset'):
        env.step(np.zeros(1, dtype=np.float32))


def test_a_vector_seed_list_seeds_each_world_and_none_continues_its_sequence():
    vector = PulltoyVectorEnv(3, 'defense')
    singles = [PulltoyEnv('defense') for _ in range(3)]
    first, _ = vector.reset(seed=[5, 9, 2])
    for world, seed in enumerate([5, 9, 2]):
        np.testing.assert_array_equal(first[world], singles[world].reset(seed=seed)[0])
    second, _ = vector.reset(seed=[None, 9, None])
    np.testing.assert_array_equal(second[0], singles[0].reset()[0])
    np.testing.assert_array_equal(second[1], first[1])
    np.testing.assert_array_equal(second[2], singles[2].reset()[0])
    assert not np.array_equal(second[0], first[0])
