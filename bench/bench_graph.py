"""
Lockstep speed of the node graph, next to a bare 3-hop DDS ring, in one run.

``python -m bench.bench_graph [--episodes 150] [--repeats 9] [--starts 10] [--work-us W]``
prints (medians of ``--repeats`` interleaved runs):

- ring: three processes passing one serialized Twist around (``ring/0 -> ring/1 -> ring/2
  -> ring/0``), the DDS floor of a 3-hop lockstep loop;
- skeleton: three processes passing the graph's own messages in its pattern and in its
  forms (serialized bytes in and out, as the nodes take and send them), with no work (sim:
  cmd_vel Twist in, robot/odom and ball/odom Odometry out; learner: both odometries in, a
  Float64 pulltoy/angle out; pulltoy: angle in, Twist out), the floor of this graph
  (target: graph >= 0.8x skeleton);
- with ``--work-us W``, the skeleton again with W us of busy work before each publish: what
  a microsecond of node work costs a step on this host (more than a microsecond where the
  cores' wake-ups get slower for it);
- graph: sim_node + pulltoy_node + learner_node as 3 processes, lockstep ``ball`` training,
  steps/s including the resets (reset service) between episodes;
- skeleton with resets, after each graph run: the skeleton, plus the graph's messages of an
  episode's end every as many steps as that run's episodes averaged (the learner's summary
  on ``learner/episode``, heard by this process as bring-up's probe hears it; the ``reset``
  call, whose server publishes the start pair before it answers; the first angle once both
  are in), still no work: the floor of the graph's whole message pattern;
- composed skeleton: the skeleton's three nodes in one process on one executor, the floor
  of the composed graph;
- composed: the same three nodes in one process on one executor (target >= 5,000 steps/s);
- discovery: from starting the processes to the first step of the loop (median, worst);
- the per-step cost of each piece of the chain in-process (where the time goes).

Targets are shown, never asserted.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

RING_SIZE = 3
RING_WARMUP = 200
SKELETON_ROLES = ('sim', 'learner', 'pulltoy')
COMPOSED_SKELETON = 'composed'  # the three roles in one process
PUBLISHES = ('robot/odom', 'ball/odom', 'pulltoy/angle', 'cmd_vel')  # a step's, in the loop


def ring_member(index: int, rounds: int) -> None:
    """One process of the ring; member 0 injects the message and times ``rounds`` laps."""
    from geometry_msgs.msg import Twist
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    from pulltoy_ros.msgs import cdr
    from pulltoy_ros.nodes.base import STREAM_QOS

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)  # as the nodes: run()
    node = rclpy.create_node(f'ring_{index}')
    executor = EventsExecutor()
    executor.add_node(node)
    out = node.create_publisher(Twist, f'ring/hop{(index + 1) % RING_SIZE}', STREAM_QOS)
    laps = [0]
    times: list[float] = []

    def forward(data: bytes) -> None:
        if index == 0:
            laps[0] += 1
            if laps[0] in (RING_WARMUP, RING_WARMUP + rounds):
                times.append(time.perf_counter())
        out.publish(data)

    node.create_subscription(Twist, f'ring/hop{index}', forward, STREAM_QOS, raw=True)

    def lead() -> None:
        close_and_time(
            executor, lambda: (out.get_subscription_count() > 0
                               and node.count_publishers('ring/hop0') > 0),
            lambda: out.publish(cdr.encode_twist(0.0, 0.0)), lambda: laps[0] > 0, times,
            'RING_RATE', rounds)
    spin_member([node], executor, lead if index == 0 else None)


def skeleton_member(role: str, rounds: int, work_us: float = 0.0, episode_steps: int = 0) -> None:
    """
    One process of the skeleton graph; ``sim`` starts the loop and times ``rounds`` steps.

    ``composed``: the three roles as three nodes on one executor in this process, the
    floor of the composed graph. ``work_us``: busy-wait that long before each publish of
    the loop (CPU time a node would spend, without touching its caches). ``episode_steps``:
    end an episode every that many steps, with the graph's messages
    (:func:`skeleton_episodes`).
    """
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    import numpy as np
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    from rclpy.publisher import Publisher
    from std_msgs.msg import Float64
    from std_srvs.srv import Trigger

    from pulltoy_ros.core.world import STATE_SIZE, WorldConfig
    from pulltoy_ros.msgs import cdr
    from pulltoy_ros.msgs.convert import reset_message, state_to_cdr
    from pulltoy_ros.nodes.base import STREAM_QOS

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)  # as the nodes: run()
    executor = EventsExecutor()
    nodes = []
    steps = [0]
    times: list[float] = []

    def busy_send(publisher, data: bytes) -> None:
        until = time.perf_counter() + work_us * 1e-6
        while time.perf_counter() < until:
            pass
        publisher.publish(data)

    send = busy_send if work_us else Publisher.publish  # without work: as before, no wrapper

    for name in SKELETON_ROLES if role == COMPOSED_SKELETON else (role,):
        node = rclpy.create_node(f'skeleton_{name}')
        executor.add_node(node)
        nodes.append(node)
        if name == 'sim':
            robot, ball = state_to_cdr(np.zeros(STATE_SIZE), WorldConfig(), 0)
            robot_pub = node.create_publisher(Odometry, 'robot/odom', STREAM_QOS)
            ball_pub = node.create_publisher(Odometry, 'ball/odom', STREAM_QOS)
            sim = node

            def publish_state(_data=None) -> None:
                steps[0] += 1
                if steps[0] in (RING_WARMUP, RING_WARMUP + rounds):
                    times.append(time.perf_counter())
                send(robot_pub, robot)
                send(ball_pub, ball)

            node.create_subscription(Twist, 'cmd_vel', publish_state, STREAM_QOS, raw=True)
            if episode_steps:
                answer = reset_message(1, 0)

                def on_reset(_request, response):
                    robot_pub.publish(robot)
                    ball_pub.publish(ball)
                    response.success = True
                    response.message = answer
                    return response

                node.create_service(Trigger, 'reset', on_reset)
        elif name == 'learner':
            angle_pub = node.create_publisher(Float64, 'pulltoy/angle', STREAM_QOS)
            angle = cdr.encode_float64(0.1)
            pair: list[bytes | None] = [None, None]

            def on_odometry(index: int, data: bytes) -> None:
                pair[index] = data
                if pair[0] is not None and pair[1] is not None:
                    pair[0] = pair[1] = None
                    send(angle_pub, angle)

            take = on_odometry if not episode_steps else skeleton_episodes(
                node, episode_steps, pair, lambda: angle_pub.publish(angle))
            node.create_subscription(Odometry, 'robot/odom', lambda d: take(0, d),
                                     STREAM_QOS, raw=True)
            node.create_subscription(Odometry, 'ball/odom', lambda d: take(1, d),
                                     STREAM_QOS, raw=True)
        else:
            cmd_pub = node.create_publisher(Twist, 'cmd_vel', STREAM_QOS)
            stop = cdr.encode_twist(0.0, 0.0)
            node.create_subscription(Float64, 'pulltoy/angle', lambda _data: send(cmd_pub, stop),
                                     STREAM_QOS, raw=True)

    def lead() -> None:
        close_and_time(
            executor, lambda: (min(robot_pub.get_subscription_count(),
                                   ball_pub.get_subscription_count()) > 0
                               and sim.count_publishers('cmd_vel') > 0),
            lambda: (robot_pub.publish(robot), ball_pub.publish(ball)),
            lambda: steps[0] > 0, times, 'SKELETON_RATE', rounds)
    spin_member(nodes, executor, lead if role in ('sim', COMPOSED_SKELETON) else None)


def skeleton_episodes(node, episode_steps: int, pair: list, send_angle):
    """
    Return a skeleton learner's odometry callback that ends episodes as learner_node does.

    After ``episode_steps`` angles: the ``reset`` request, then the summary on
    ``learner/episode``; the next angle once the answer and the start pair are both in.
    """
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.callback_groups import ReentrantCallbackGroup
    from std_srvs.srv import Trigger

    from pulltoy_ros.msgs import cdr
    from pulltoy_ros.nodes.base import EPISODE_QOS

    episode_pub = node.create_publisher(DiagnosticStatus, 'learner/episode', EPISODE_QOS)
    summary = cdr.encode_diagnostic_status(  # the size and keys of learner_node's
        DiagnosticStatus.OK[0], 'learner_node/episode', 'episode 10: failure',
        {'episode': '10', 'return': '-0.97', 'steps': str(episode_steps), 'success': 'False',
         'epsilon': '0.1', 'mode': 'train', 'task': 'ball', 'stamp_ns': '123456789000'})
    client = node.create_client(Trigger, 'reset', callback_group=ReentrantCallbackGroup())
    request = Trigger.Request()
    angles = [0]  # sent this episode
    waiting = [False]

    def act() -> None:
        pair[0] = pair[1] = None
        if angles[0] < episode_steps:
            angles[0] += 1
            send_angle()
            return
        angles[0] = 0
        waiting[0] = True
        client.call_async(request).add_done_callback(on_answer)
        episode_pub.publish(summary)

    def on_answer(_future) -> None:
        waiting[0] = False
        if pair[0] is not None and pair[1] is not None:
            act()

    def on_odometry(index: int, data: bytes) -> None:
        pair[index] = data
        if not waiting[0] and pair[0] is not None and pair[1] is not None:
            act()

    # A request sent before the server matched would be lost (the loop stalls); the sim
    # resends its kick until the loop closes, so waiting here loses nothing.
    if not client.wait_for_service(timeout_sec=60.0):
        raise RuntimeError('the skeleton sim never served reset')
    return on_odometry


def close_and_time(executor, matched, kick, started, times: list[float], key: str,
                   rounds: int) -> None:
    """Wait for the loop's peers, resend ``kick`` until the loop closes, print its rate."""
    while not matched():
        executor.spin_once(timeout_sec=0.01)
    while not started():
        kick()
        deadline = time.monotonic() + 0.2
        while not started() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
    while len(times) < 2:
        executor.spin_once(timeout_sec=0.1)
    print(f'{key}={rounds / (times[1] - times[0]):.1f}', flush=True)


def spin_member(nodes, executor, lead) -> None:
    """Run ``lead`` (the timing member) or spin as the nodes do until stopped; shut down."""
    import rclpy

    from pulltoy_ros.nodes.rclpy_workarounds import spin, stop_on_signals
    try:
        if lead is not None:
            lead()  # Python's own SIGINT handler: a Ctrl-C raises KeyboardInterrupt here
        else:
            spin(executor, stop_on_signals())
    except KeyboardInterrupt:
        pass
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


def bench_skeleton(rounds: int, work_us: float = 0.0, episode_steps: int = 0) -> float:
    """Return the steps/s of the 3-process skeleton graph (the graph's messages, no work)."""
    return _bench_members('--skeleton-role', SKELETON_ROLES, 'SKELETON_RATE', rounds,
                          ('--work-us', str(work_us), '--episode-steps', str(episode_steps)),
                          episodes_heard=episode_steps > 0)


def bench_composed_skeleton(rounds: int) -> float:
    """Return the steps/s of the skeleton's three nodes on one executor in one process."""
    return _bench_members('--skeleton-role', [COMPOSED_SKELETON], 'SKELETON_RATE', rounds)


def bench_ring(rounds: int) -> float:
    """Laps per second of the 3-process ring (each lap = one lockstep-like step)."""
    return _bench_members('--ring-member', [str(i) for i in range(RING_SIZE)], 'RING_RATE',
                          rounds)


def _bench_members(flag: str, members, key: str, rounds: int,
                   extra: tuple[str, ...] = (), episodes_heard: bool = False) -> float:
    """
    Start one process per member (the first one times); return the rate it prints.

    ``episodes_heard``: subscribe to ``learner/episode`` as bring-up's probe does.
    """
    from diagnostic_msgs.msg import DiagnosticStatus

    from pulltoy_ros.testing.harness import RosGraph

    with RosGraph() as graph:
        if episodes_heard:
            graph.collect('learner/episode', DiagnosticStatus, qos=100, publishers=0)
        others = [graph.start('bench.bench_graph', args=[flag, member, *extra], wait=False)
                  for member in members[1:]]
        head = graph.start('bench.bench_graph', wait=False,
                           args=[flag, members[0], '--rounds', str(rounds), *extra])
        graph.spin_until(lambda: f'{key}=' in head.log() or head.returncode is not None, 120.0,
                         f'the {key} result')
        if f'{key}=' not in head.log():
            raise RuntimeError(f'{members[0]} failed:\n{head.log()}')
        rate = float(head.log().split(f'{key}=')[1].split()[0])
        del others
    return rate


def bench_graph(episodes: int, composed: bool, seed: int = 0):
    from pulltoy_ros.tools.bringup import GraphOptions, run_graph

    options = GraphOptions(task='ball', episodes=episodes, seed=seed, composed=composed,
                           isolated=True, progress=False, record=False)
    return run_graph(options)


def profile_chain(repeats: int = 2000) -> list[tuple[str, float]]:
    """Microseconds per call of each piece a lockstep step runs through, in-process."""
    import numpy as np

    from pulltoy_ros.core.agent import Agent
    from pulltoy_ros.core.args import LearnerArgs
    from pulltoy_ros.core.control import angle_to_twist, twist_to_wheels
    from pulltoy_ros.core.world import World, WorldConfig
    from pulltoy_ros.msgs import cdr
    from pulltoy_ros.msgs.cdr_kernels import (
        AngleTwister, compile_all_kernels, OdometryPairDecoder, OdometryPairEncoder)
    from pulltoy_ros.msgs.convert import cdr_to_state, state_to_cdr
    from pulltoy_ros.nodes.learner_node import state_bounds

    compile_all_kernels()  # a cache load is not a step
    config = WorldConfig()
    world = World(config)
    world.reset(np.random.default_rng(0))
    agent = Agent(LearnerArgs(task='ball'), config)
    raw = state_to_cdr(world.state[:, 0], config, 0)
    state = cdr_to_state(*raw, config)
    encoder = OdometryPairEncoder()
    decoder = OdometryPairDecoder(config.wheel_separation, state_bounds(config))
    twister = AngleTwister()
    angle = cdr.encode_float64(0.3)
    twist = cdr.encode_twist(0.3, 1.0)
    law = (False, 1.0, 1.0, config.wheel_separation, config.max_wheel_speed)

    def timed(function) -> float:
        start = time.perf_counter()
        for _ in range(repeats):
            function()
        return (time.perf_counter() - start) / repeats * 1e6

    # Each node's every-step call (what it runs for a usable message), then the general
    # path's pieces it replaces, indented.
    return [
        ('sim: OdometryPairEncoder.step', timed(lambda: encoder.step(twist, world, 0))),
        ('  decode_twist', timed(lambda: cdr.decode_twist(twist))),
        ('  twist_to_wheels', timed(lambda: twist_to_wheels(0.3, 1.0, 0.075))),
        ('  World(N=1).step', timed(lambda: world.step(0.5, 0.4))),
        ('  OdometryPairEncoder.encode', timed(lambda: encoder.encode(
            world.state[:, 0], 0, config.wheel_separation))),
        ('  (state_to_cdr, the general path)', timed(lambda: state_to_cdr(
            world.state[:, 0], config, 0))),
        ('learner: OdometryPairDecoder.step', timed(lambda: decoder.step(*raw, agent))),
        ('  OdometryPairDecoder.state', timed(lambda: decoder.state(*raw))),
        ('  (cdr_to_state, the general path)', timed(lambda: cdr_to_state(*raw, config))),
        ('  Agent.step', timed(lambda: agent.step(state))),
        ('learner: encode_float64', timed(lambda: cdr.encode_float64(0.3))),
        ('pulltoy: AngleTwister.twist_of', timed(lambda: twister.twist_of(angle, *law))),
        ('  decode_float64', timed(lambda: cdr.decode_float64(angle))),
        ('  angle_to_twist', timed(lambda: angle_to_twist(
            0.3, 'pulltoy', 1.0, 1.0, 0.075, 1.2))),
        ('  encode_twist', timed(lambda: cdr.encode_twist(0.3, 1.0))),
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--ring-member', type=int, default=-1, help=argparse.SUPPRESS)
    parser.add_argument('--skeleton-role', choices=(*SKELETON_ROLES, COMPOSED_SKELETON),
                        help=argparse.SUPPRESS)
    parser.add_argument('--rounds', type=int, default=3000)
    parser.add_argument('--episodes', type=int, default=150)
    # A run lasts a few seconds, and this host's speed moves by a quarter between them:
    # per-run ratios of 0.5-1.1 around a median of 0.8 (BENCHMARKS.md), so the median of
    # three is a coin toss at the target.
    parser.add_argument('--repeats', type=int, default=9)
    parser.add_argument('--starts', type=int, default=10, help='bring-ups timed for discovery')
    parser.add_argument('--episode-steps', type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument('--work-us', type=float, default=0.0,
                        help='also time the skeleton with this much busy work before each '
                        'publish (what a microsecond of node work costs the loop here)')
    args, _ = parser.parse_known_args(argv)
    if args.ring_member >= 0:
        ring_member(args.ring_member, args.rounds)
        return 0
    if args.skeleton_role:
        skeleton_member(args.skeleton_role, args.rounds, args.work_us, args.episode_steps)
        return 0
    # Interleaved repeats: the ratio of each repeat is measured under the same load.
    rings, skeletons, graphs, composed_skeletons, composeds = [], [], [], [], []
    worked: list[float] = []  # the skeleton with --work-us
    resetting: list[float] = []  # the skeleton with the graph run's episode ends
    for seed in range(args.repeats):
        rings.append(bench_ring(args.rounds))
        skeletons.append(bench_skeleton(args.rounds))
        if args.work_us:
            worked.append(bench_skeleton(args.rounds, args.work_us))
        graphs.append(bench_graph(args.episodes, composed=False, seed=seed))
        resetting.append(bench_skeleton(args.rounds, episode_steps=round(
            graphs[-1].steps / len(graphs[-1].episodes))))
        composed_skeletons.append(bench_composed_skeleton(args.rounds))
        composeds.append(bench_graph(args.episodes, composed=True, seed=seed))
    ring = statistics.median(rings)
    graph = sorted(graphs, key=lambda run: run.steps_per_second)[len(graphs) // 2]
    composed = sorted(composeds, key=lambda run: run.steps_per_second)[len(composeds) // 2]
    skeleton = statistics.median(skeletons)
    ratios = [run.steps_per_second / floor for run, floor in zip(graphs, skeletons)]
    ring_ratios = [run.steps_per_second / lap for run, lap in zip(graphs, rings)]
    whole_ratios = [run.steps_per_second / floor for run, floor in zip(graphs, resetting)]
    print(f'medians of {args.repeats} interleaved runs')
    print(f'ring (3 processes, Twist)      {ring:8.0f} steps/s  '
          f"(all: {', '.join(f'{r:.0f}' for r in rings)})")
    print(f'skeleton (the graph, no work)  {skeleton:8.0f} steps/s  '
          f"(all: {', '.join(f'{r:.0f}' for r in skeletons)})")
    if worked:
        added = [1e6 / busy - 1e6 / floor for busy, floor in zip(worked, skeletons)]
        print(f'skeleton + {args.work_us:g} us work a publish {statistics.median(worked):6.0f} '
              f'steps/s  (a step {statistics.median(added):+.0f} us for '
              f'{len(PUBLISHES) * args.work_us:g} us of work; per run '
              f"{', '.join(f'{a:+.0f}' for a in added)})")
    print(f'graph (3 processes, lockstep)  {graph.steps_per_second:8.0f} steps/s  '
          f'= {statistics.median(ratios):.2f}x skeleton (target >= 0.8x; per run '
          f"{', '.join(f'{r:.2f}' for r in ratios)}), {statistics.median(ring_ratios):.2f}x "
          f'ring  [{graph.summary()}]')
    print(f'skeleton with resets           {statistics.median(resetting):8.0f} steps/s  '
          f"(all: {', '.join(f'{r:.0f}' for r in resetting)}): the graph "
          f'= {statistics.median(whole_ratios):.2f}x it (per run '
          f"{', '.join(f'{r:.2f}' for r in whole_ratios)})")
    print(f'composed skeleton (1 process)  {statistics.median(composed_skeletons):8.0f} steps/s  '
          f"(all: {', '.join(f'{r:.0f}' for r in composed_skeletons)}): the most any "
          'composed graph reaches with these executors and messages')
    print(f'composed (1 process)           {composed.steps_per_second:8.0f} steps/s  '
          f'(target >= 5,000)  [{composed.summary()}]')
    discovery = [run.discovery for run in graphs] + [
        bench_graph(2, composed=False, seed=args.repeats + i).discovery
        for i in range(args.starts - len(graphs))]
    print(f'discovery to first step over {len(discovery)} bring-ups: median '
          f'{statistics.median(discovery):.2f} s, worst {max(discovery):.2f} s '
          f'(all: {", ".join(f"{d:.2f}" for d in discovery)})')
    print('per-step cost in-process (us per call):')
    for name, micros in profile_chain():
        print(f'  {name:34s} {micros:7.1f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
