"""The step-by-step Agent: its API, and that it is the batched trainer at N = 1."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pulltoy_ros.core.agent import Agent, EpisodeResult, Mode
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.errors import ConfigError, QTableError
from pulltoy_ros.core.qlearning import generators
from pulltoy_ros.core.robots import robot_config
from pulltoy_ros.core.trainer import train
from pulltoy_ros.core.world import STATE_SIZE, World
import pytest

ARGS = LearnerArgs(init='zero', actions='even', num_worlds=1, episodes=6, eval_every=0,
                   epsilon_start=0.5, epsilon_decay_episodes=4, init_episodes=64)


def run_agent(agent: Agent, episodes: int, world_rng: np.random.Generator):
    """Drive World(1) with the agent like a lockstep sim node: step, publish, reset at done."""
    world = World(agent.problem.world, 1)
    world.reset(world_rng, agent.problem.scenario)
    results = []
    while len(results) < episodes:
        result = agent.step(world.state)
        if result.done:
            results.append(agent.last_episode)
            world.reset(world_rng, agent.problem.scenario)
        else:
            world.step(*agent.problem.wheels(np.array([result.angle])))
    return results


@pytest.mark.parametrize('init', ['zero', 'pulltoy'])
def test_agent_on_one_world_reproduces_the_trainer(init):
    args = LearnerArgs(**{**ARGS.__dict__, 'init': init})
    trained = train(args)
    agent = Agent(args)
    results = run_agent(agent, len(trained.returns), generators(args.seed).world)
    np.testing.assert_array_equal(agent.table, trained.table)
    assert [r.ret for r in results] == trained.returns.tolist()
    assert [r.steps for r in results] == trained.steps.tolist()
    assert [r.success for r in results] == trained.success.tolist()


def test_same_seed_same_episodes_other_seed_differs():
    seeded = LearnerArgs(**{**ARGS.__dict__, 'init': 'pulltoy'})
    agents = [Agent(seeded), Agent(seeded), Agent(LearnerArgs(**{**seeded.__dict__, 'seed': 2}))]
    results = [run_agent(agent, 3, np.random.default_rng(5)) for agent in agents]
    assert results[0] == results[1]
    np.testing.assert_array_equal(agents[0].table, agents[1].table)
    assert not np.array_equal(agents[0].table, agents[2].table)


def test_episode_results_count_up_and_the_next_step_starts_a_new_episode():
    agent = Agent(ARGS)
    results = run_agent(agent, 2, np.random.default_rng(0))
    assert [r.episode for r in results] == [0, 1]
    assert all(isinstance(r, EpisodeResult) and r.steps >= 1 for r in results)
    assert agent.episodes == 2 and not agent.in_episode


def test_done_step_returns_angle_zero_and_the_reward():
    agent = Agent(LearnerArgs(task='ball', init='pulltoy', init_episodes=64), mode='pulltoy')
    world = World(agent.problem.world, 1)
    world.reset(np.random.default_rng(1))
    while True:
        result = agent.step(world.state)
        if result.done:
            break
        world.step(*agent.problem.wheels(np.array([result.angle])))
    assert result.angle == 0.0 and result.action == -1
    assert result.success and result.reward == 1.0
    assert agent.last_episode.success


def test_eval_and_pulltoy_modes_do_not_learn():
    for mode in (Mode.EVAL, 'pulltoy'):
        agent = Agent(ARGS, mode=mode)
        before = agent.table.copy()
        run_agent(agent, 2, np.random.default_rng(0))
        np.testing.assert_array_equal(agent.table, before)
        assert agent.epsilon == 0.0


def test_train_mode_learns():
    agent = Agent(LearnerArgs(**{**ARGS.__dict__, 'init': 'pulltoy'}))
    before = agent.table.copy()
    run_agent(agent, 2, np.random.default_rng(0))
    assert not np.array_equal(agent.table, before)


def test_accepts_flat_and_column_states_and_refuses_bad_ones():
    agent = Agent(ARGS, mode='eval')
    world = World(agent.problem.world, 1)
    world.reset(np.random.default_rng(0))
    assert not agent.step(world.state.ravel()).done
    assert not agent.step(world.state).done
    with pytest.raises(ConfigError, match='state must have 9 entries'):
        agent.step(np.zeros(STATE_SIZE + 1))
    bad = world.state.copy()
    bad[0] = np.nan
    with pytest.raises(ConfigError, match='state must be finite'):
        agent.step(bad)


def test_abandon_drops_the_running_episode():
    agent = Agent(ARGS)
    world = World(agent.problem.world, 1)
    world.reset(np.random.default_rng(0))
    agent.step(world.state)
    agent.abandon()
    assert not agent.in_episode
    assert agent.step(world.state).reward == 0.0


def test_save_and_load_resume_table_and_episode_count(tmp_path: Path):
    agent = Agent(ARGS)
    run_agent(agent, 2, np.random.default_rng(0))
    path = tmp_path / 'q.npz'
    agent.save(path)
    resumed = Agent.load(path, ARGS, mode='train')
    np.testing.assert_array_equal(resumed.table, agent.table)
    assert resumed.episodes == 2 and resumed.mode is Mode.TRAIN
    with pytest.raises(QTableError, match='field "actions"'):
        Agent.load(path, LearnerArgs(actions='uneven'))


def test_an_agent_saves_its_robot_and_loads_only_on_it_unless_allowed(tmp_path: Path):
    path = tmp_path / 'q.npz'
    Agent(ARGS, robot_config('ideal')).save(path)
    with pytest.raises(QTableError, match="field \"robot\" is 'ideal', the world is robot 'vss'"):
        Agent.load(path, ARGS)
    assert Agent.load(path, ARGS, robot_config('ideal')).problem.world.robot == 'ideal'
    assert Agent.load(path, ARGS, allow_other_robot=True).problem.world.robot == 'vss'


def test_table_of_the_wrong_shape_is_refused():
    with pytest.raises(ConfigError, match='does not match'):
        Agent(ARGS, table=np.zeros((3, 3)))
    with pytest.raises(ConfigError, match='train, eval, pulltoy'):
        Agent(ARGS, mode='explore')
