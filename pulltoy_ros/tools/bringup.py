"""
``pulltoy graph``: bring the node graph up without ``ros2 launch``.

Each node runs as its own OS process with ``--ros-args --params-file <generated>`` (or,
with ``--composed``, all three in one process on one executor). The bring-up waits until
the graph is matched, shows one progress tick per finished episode (from
``learner/episode``), stops after ``--episodes`` and, on Ctrl-C / SIGTERM or at the end,
stops every child (SIGINT, SIGKILL after a timeout, then ``fastdds shm clean`` if one had
to be killed) so nothing keeps running and no ``/dev/shm`` file is left behind.

The parameters come from ``config/pulltoy.yaml`` (``--params-file``) with the command
line's choices written into the node sections of a generated copy (keyed ``/**/<node>``,
so they apply in any namespace), so the same file serves ``ros2 run`` and both modes.
``--namespace NS`` starts every node (and the probe) under ``NS`` with ``/clock`` remapped
to ``NS/clock``, so that several graphs share one domain. :func:`run_graph` is the Python
entry point.
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import json
import os
from pathlib import Path
import signal
import sys
import tempfile
import time
from typing import Any

from pulltoy_ros.core.agent import Mode
from pulltoy_ros.core.errors import ConfigError, PulltoyError
from pulltoy_ros.core.files import write_text
from pulltoy_ros.core.robots import DEFAULT_ROBOT
from pulltoy_ros.core.tasks import Task
from pulltoy_ros.tools.argtypes import (
    InputFile, Number, OutputDir, OutputFile, POSITIVE_INT, SEED)
from pulltoy_ros.tools.progress import Progress
from pulltoy_ros.tools.robot_args import add_robot_argument
from pulltoy_ros.tools.view_options import add_view_arguments
from pulltoy_ros.view import DEFAULT_HOST, DEFAULT_PORT, ws_url

NODES = ('sim_node', 'pulltoy_node', 'learner_node')
COMPOSED_MODULE = 'pulltoy_ros.nodes.composed'
# Every node of a graph gets this: /clock becomes <namespace>/clock (/clock in the root).
CLOCK_REMAP = {'/clock': 'clock'}


@dataclasses.dataclass
class GraphOptions:
    """What one bring-up runs; the CLI flags map one to one."""

    task: str = 'ball_to_goal'
    robot: str = DEFAULT_ROBOT       # profile of core.robots, for every node
    episodes: int = 200
    seed: int = 0                    # sim starts; the learner uses seed + 1
    mode: str = Mode.TRAIN.value     # the learner's mode parameter: a Mode's value
    table: str = ''                  # Q-table to resume from / save to
    composed: bool = False
    lockstep: bool = True
    params_file: str = ''            # default: the package's config/pulltoy.yaml
    overrides: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)
    namespace: str = ''              # every node under it ('' = the root namespace)
    isolated: bool = False           # lease a private ROS_DOMAIN_ID (tests, main job)
    record: bool = True              # record the run with recorder_node (issue 5)
    bag: str = ''                    # recorder output path
    timeout: float = 600.0           # s for the whole run
    workdir: str = ''                # generated params and logs (default: a temp dir)
    progress: bool = True
    view: bool = False               # serve the run to Foxglove with view_node (issue 14)
    view_host: str = DEFAULT_HOST    # this machine only; the protocol has no authentication
    view_port: int = DEFAULT_PORT
    view_wait: bool = False          # keep the sim paused until a Foxglove client listens


@dataclasses.dataclass
class GraphResult:
    """Outcome of one bring-up run."""

    episodes: list[dict[str, Any]]
    wall: float                      # s from the first step to the last episode
    discovery: float                 # s from starting the processes to the first step
    steps: int

    @property
    def success_rate(self) -> float:
        return sum(e['success'] for e in self.episodes) / max(len(self.episodes), 1)

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.wall if self.wall > 0 else 0.0

    def summary(self) -> str:
        return (f'{len(self.episodes)} episodes, success {100 * self.success_rate:.1f} %, '
                f'{self.steps} steps in {self.wall:.2f} s ({self.steps_per_second:.0f} '
                f'steps/s), graph matched and first step after {self.discovery:.2f} s')


def default_params_file() -> Path:
    """config/pulltoy.yaml of the source tree, else of the installed share directory."""
    candidates = [Path(__file__).parents[2] / 'config' / 'pulltoy.yaml',
                  Path(sys.prefix) / 'share' / 'pulltoy_ros' / 'config' / 'pulltoy.yaml']
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.append(Path(get_package_share_directory('pulltoy_ros')) / 'config'
                          / 'pulltoy.yaml')
    except (ImportError, LookupError, OSError, ValueError):
        pass
    for candidate in candidates:
        if candidate.exists():
            return candidate
    raise FileNotFoundError(f'no pulltoy.yaml in {", ".join(map(str, candidates))}')


def node_parameters(options: GraphOptions) -> dict[str, dict[str, Any]]:
    """Return the per-node values the options impose on the params file."""
    values = {
        'sim_node': {'lockstep': options.lockstep, 'seed': options.seed,
                     'scenario': Task.parse(options.task).scenario.value,
                     'robot': options.robot},
        'pulltoy_node': {'robot': options.robot},
        'learner_node': {'task': options.task, 'episodes': options.episodes,
                         'mode': options.mode, 'table': options.table,
                         'seed': options.seed + 1, 'robot': options.robot},
    }
    values['learner_node'].update(table_problem(options.table))
    for node, extra in options.overrides.items():
        values.setdefault(node, {}).update(extra)
    return values


def table_problem(path: str) -> dict[str, Any]:
    """
    Return the problem fields (action set, target, edges, ...) of an existing Q-table file.

    The learner node then drives the table with the problem it was trained on (a
    ``ball_to_goal`` table of ``pulltoy train`` follows the To-Goal target, which the params
    file's defaults do not); a missing file (a fresh run) gives nothing.
    """
    if not path or not Path(path).is_file():
        return {}
    from pulltoy_ros.core.qtable import LATER_FIELDS, load_table, PROBLEM_FIELDS
    _, meta = load_table(path)
    problem = {name: meta.get(name, LATER_FIELDS.get(name)) for name in PROBLEM_FIELDS
               if name != 'task'}
    return {k: [float(x) for x in v] if isinstance(v, list) else v for k, v in problem.items()}


def node_section(node: str) -> str:
    """Return the params-file key of a node's own section in any namespace."""
    return f'/**/{node}'


def write_params_file(options: GraphOptions, path: Path) -> Path:
    """
    Copy the params file with the options' values in its ``/**/<node>`` sections.

    Those sections move to the end of the copy: rclpy applies the sections that match a
    node in file order, so the options' values win over any other section.
    """
    import yaml
    source = Path(options.params_file) if options.params_file else default_params_file()
    document = yaml.safe_load(source.read_text()) or {}
    for node, values in node_parameters(options).items():
        section = document.pop(node_section(node), None) or {}
        section.setdefault('ros__parameters', {}).update(values)
        document[node_section(node)] = section
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


def graph_namespace(text: str) -> str:
    """Return ``text`` as an absolute ROS namespace (``team1`` -> ``/team1``; '' stays)."""
    from rclpy.exceptions import InvalidNamespaceException
    from rclpy.validate_namespace import validate_namespace
    if not text.strip('/'):
        return ''
    namespace = '/' + text.strip('/')
    try:
        validate_namespace(namespace)
    except InvalidNamespaceException as error:
        reason = str(error).splitlines()[0].rstrip(':')  # rclpy adds the name and a caret
        raise ConfigError(f'namespace {text!r} is not a ROS namespace: {reason}') from None
    return namespace


def episode_record(status) -> dict[str, Any]:
    """Return the key/values of a learner/episode DiagnosticStatus as Python values."""
    record: dict[str, Any] = {}
    for pair in status.values:
        if pair.key == 'success':
            record[pair.key] = pair.value == 'True'
        elif pair.key in ('episode', 'steps', 'stamp_ns'):
            record[pair.key] = int(pair.value)
        elif pair.key in ('return', 'epsilon'):
            record[pair.key] = float(pair.value)
        else:
            record[pair.key] = pair.value
    return record


def subscriber_names(node, topic: str) -> set[str]:
    """Names of the nodes the graph shows subscribing to ``topic`` (relative to the probe)."""
    name = node.resolve_topic_name(topic)
    return {info.node_name for info in node.get_subscriptions_info_by_topic(name)}


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def run_graph(options: GraphOptions) -> GraphResult:
    """Start the graph, run ``options.episodes`` episodes, stop everything; see module doc."""
    from pulltoy_ros.tools.node_graph import DomainLease, NodeGraph, PROFILE_FILE

    if options.episodes < 1:
        raise ConfigError(f'episodes must be >= 1 for a bring-up run, got {options.episodes}')
    namespace = graph_namespace(options.namespace)
    if options.view:
        from pulltoy_ros.view.server import check_address
        check_address(options.view_host, options.view_port)  # before any process starts
    tmp = None if options.workdir else tempfile.TemporaryDirectory(prefix='pulltoy_graph_')
    workdir = Path(options.workdir or tmp.name)
    workdir.mkdir(parents=True, exist_ok=True)
    # The sim starts paused so that the probe matches first (see _drive); with a recorder
    # (or a view the run waits for), it sends its first state only once that reader is
    # matched too: the probe seeing the reader does not mean the sim's writer has matched
    # it, and a short run can be over before it does.
    sim = {**options.overrides.get('sim_node', {}), 'start_paused': True,
           'lockstep_subscribers': 1 + options.record + options.view_wait}
    paused = dataclasses.replace(options, overrides={**options.overrides, 'sim_node': sim})
    params = write_params_file(paused, workdir / 'params.yaml')
    lease = None
    env = None
    if not options.isolated:
        lease = DomainLease(int(os.environ.get('ROS_DOMAIN_ID', '0') or 0), None)
        env = dict(os.environ)
        env.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(PROFILE_FILE))
    previous = {number: signal.signal(number, _interrupt)
                for number in (signal.SIGTERM, signal.SIGINT)}
    try:
        with NodeGraph(lease, workdir, probe_name='pulltoy_bringup', env=env,
                       namespace=namespace) as graph:
            for number in previous:  # from here on, stop at the probe's next safe point
                signal.signal(number, graph.stop_signal)
            return _drive(graph, options, params)
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        if tmp is not None:
            tmp.cleanup()


def _drive(graph, options: GraphOptions, params: Path) -> GraphResult:
    from diagnostic_msgs.msg import DiagnosticStatus
    from std_msgs.msg import Float64
    from std_srvs.srv import SetBool

    started = time.monotonic()
    episodes = graph.collect('learner/episode', DiagnosticStatus, qos=100, publishers=0)
    first_step: list[float] = []

    def on_reward(msg) -> None:
        if not first_step:
            first_step.append(time.monotonic())

    reward_sub = graph.node.create_subscription(Float64, 'learner/reward', on_reward, 10)
    if options.record:
        bag = options.bag or str(Path('bags') / time.strftime('graph_%Y%m%d_%H%M%S'))
        label = (f'experiment=graph;controller=pulltoy;task={options.task};mode={options.mode}'
                 f';robot={options.robot}')
        graph.start('recorder_node', params={'output': bag, 'metadata': label},
                    params_file=params, remaps=CLOCK_REMAP)
    if options.view:
        start_view(graph, options, params)
    if options.composed:
        graph.start(COMPOSED_MODULE, params_file=params, remaps=CLOCK_REMAP, wait=False)
    else:
        for name in NODES:
            graph.start(name, params_file=params, remaps=CLOCK_REMAP, wait=False)
    for name in NODES:
        graph.wait_for_node(name, timeout=30.0, namespace=graph.namespace or '/')
    # The sim starts paused: resume only once the probe hears the learner, so no episode
    # is lost to late discovery.
    graph.spin_until(lambda: episodes.subscription.get_publisher_count() > 0
                     and reward_sub.get_publisher_count() > 0, 30.0,
                     "the learner's learner/episode and learner/reward")
    graph.sync_with('learner_node')
    if options.record:
        # Resume only once the recorder subscribes to the state, or the first one is lost.
        graph.spin_until(lambda: 'recorder_node' in subscriber_names(graph.node, 'robot/odom'),
                         30.0, "the recorder's robot/odom subscription")
    if options.view_wait:
        address = ws_url(options.view_host, options.view_port)
        print(f'waiting for a Foxglove client on {address} ...', file=sys.stderr)
        graph.spin_until(lambda: 'view_node' in subscriber_names(graph.node, 'robot/odom'),
                         options.timeout, 'a Foxglove client of the view')
    graph.call(SetBool, 'pause', SetBool.Request(data=False), timeout=30.0)
    graph.spin_until(lambda: bool(first_step), 30.0, 'the first step of the graph')
    graph.node.destroy_subscription(reward_sub)  # the probe should not slow the loop
    discovery = first_step[0] - started
    deadline = first_step[0] + options.timeout
    label = f'{options.task} {"composed" if options.composed else "3 processes"}'
    stream = sys.stderr if options.progress else io.StringIO()
    with Progress(options.episodes, label, stream) as bar:
        seen = wins = 0
        while seen < options.episodes:
            graph.spin_until(lambda: len(episodes) > seen, max(deadline - time.monotonic(), 0.1),
                             f'episode {seen + 1} of {options.episodes}')
            # Only the new ones: the probe must keep up with the learner's keep-last queue
            # (summing over every episode at each one lost episodes past 2,000 at 125/s).
            fresh = [episode_record(m) for m in episodes.messages[seen:]]
            seen = len(episodes)
            wins += sum(record['success'] for record in fresh)
            bar.update(len(fresh), f'success {100 * wins / seen:.0f} %')
    wall = time.monotonic() - first_step[0]
    records = [episode_record(m) for m in episodes.messages[:options.episodes]]
    return GraphResult(records, wall, discovery, sum(r['steps'] for r in records))


def start_view(graph, options: GraphOptions, params: Path) -> None:
    """Start view_node and wait until it serves (it subscribes only once a client listens)."""
    graph.start('view_node', params={'host': options.view_host, 'port': options.view_port},
                params_file=params, remaps=CLOCK_REMAP, timeout=30.0)
    print(f'Foxglove view of the run: {ws_url(options.view_host, options.view_port)} '
          '(Foxglove: Open connection; layout config/foxglove-layout.json)', file=sys.stderr)


def run_main_job(out: str | os.PathLike = 'out/main', episodes: int = 100,
                 bag: str = '', robot: str = DEFAULT_ROBOT) -> GraphResult:
    """
    Run the README's main-job part: a short lockstep ``ball_to_goal`` learning run.

    Three node processes in a private domain; prints progress and the result, and writes
    ``graph_result.json`` (summary and every episode) and the Q-table into ``out``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    table = out / 'graph_ball_to_goal.npz'
    table.unlink(missing_ok=True)  # a fresh, reproducible run rather than a resumed one
    options = GraphOptions(task='ball_to_goal', episodes=episodes, isolated=True,
                           table=str(table), workdir=str(out / 'graph'), bag=bag, robot=robot)
    result = run_graph(options)
    summary = {'robot': robot, 'success_rate': result.success_rate, 'steps': result.steps,
               'wall_s': result.wall, 'steps_per_s': result.steps_per_second,
               'first_step_s': result.discovery}
    write_text(out / 'graph_result.json',
               json.dumps({'summary': summary, 'episodes': result.episodes}, indent=1))
    print(f'node graph (lockstep, 3 processes): {result.summary()}')
    return result


def run_main_eval(out: str | os.PathLike = 'out/main', episodes: int = 100,
                  robot: str = DEFAULT_ROBOT) -> tuple[GraphResult, float]:
    """
    Train ``ball_to_goal`` at the defaults in-process, run the table greedily in the graph.

    The training is ``pulltoy train --task ball_to_goal``'s; the graph run is ``--mode
    eval`` of the 3-process node graph. Returns the graph's result and the in-process
    greedy success on the 1000 starts of ``pulltoy evaluate``; both go into
    ``graph_eval_result.json`` in ``out``.
    """
    from pulltoy_ros.core.args import LearnerArgs
    from pulltoy_ros.core.episodes import Problem
    from pulltoy_ros.core.qtable import save_table
    from pulltoy_ros.core.robots import robot_config
    from pulltoy_ros.core.trainer import evaluate, train
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    args = LearnerArgs.for_task('ball_to_goal', eval_every=0)
    config = robot_config(robot)
    trained = train(args, config)
    table = out / 'graph_eval_ball_to_goal.npz'
    save_table(table, trained.table, args, robot, episodes=len(trained.returns))
    in_process = float(evaluate(Problem.from_args(args, config), trained.table,
                                IN_PROCESS_STARTS).episodes.success.mean())
    options = GraphOptions(task='ball_to_goal', episodes=episodes, isolated=True, mode='eval',
                           table=str(table), workdir=str(out / 'graph_eval'), record=False,
                           robot=robot)
    result = run_graph(options)
    summary = {'robot': robot, 'success_rate': result.success_rate,
               'in_process_success_rate': in_process, 'in_process_starts': IN_PROCESS_STARTS,
               'steps': result.steps, 'wall_s': result.wall}
    (out / 'graph_eval_result.json').write_text(
        json.dumps({'summary': summary, 'episodes': result.episodes}, indent=1))
    print(f'node graph (eval of the default ball_to_goal table): {result.summary()}; '
          f'in-process {100 * in_process:.1f} % over {IN_PROCESS_STARTS} starts')
    return result, in_process


IN_PROCESS_STARTS = 1000  # the starts of `pulltoy evaluate`


# -- CLI verb ---------------------------------------------------------------------------

def add_arguments(parser: argparse.ArgumentParser) -> None:
    defaults = GraphOptions()
    parser.add_argument('--task', default=defaults.task,
                        choices=[t.value for t in Task], help='learning task')
    add_robot_argument(parser)
    parser.add_argument('--episodes', type=POSITIVE_INT, default=defaults.episodes)
    parser.add_argument('--seed', type=SEED, default=defaults.seed)
    parser.add_argument('--mode', default=defaults.mode, choices=[m.value for m in Mode])
    parser.add_argument('--table', type=OutputFile(),
                        help='Q-table .npz to resume from and save to')
    parser.add_argument('--composed', action='store_true',
                        help='all nodes in one process on one executor')
    parser.add_argument('--realtime', action='store_true', help='real time instead of lockstep')
    parser.add_argument('--params-file', type=InputFile(), help='default: config/pulltoy.yaml')
    parser.add_argument('--namespace', default='', type=namespace_argument,
                        help='run every node under this namespace, /clock as NS/clock '
                             '(several graphs in one domain)')
    parser.add_argument('--isolated', action='store_true',
                        help='private ROS_DOMAIN_ID, localhost only (as the tests)')
    parser.add_argument('--record', action=argparse.BooleanOptionalAction,
                        default=defaults.record,
                        help='record the run to an MCAP bag with recorder_node (default: on)')
    parser.add_argument('--bag', type=OutputFile(new=True), help='recorder output path')
    parser.add_argument('--timeout', type=Number(float, 0, above=True), default=defaults.timeout,
                        help='s for the whole run (default: %(default)s)')
    parser.add_argument('--workdir', type=OutputDir(), help='keep generated params and logs here')
    add_view_arguments(parser, 'the run (view_node)')
    parser.add_argument('--view-wait', action='store_true',
                        help='with --view: start the run only once a Foxglove client listens')


def namespace_argument(text: str) -> str:
    """``--namespace``: an absolute ROS namespace, or a usage error."""
    try:
        return graph_namespace(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def main(args: argparse.Namespace) -> int:
    paths = {name: str(getattr(args, name) or '') for name in
             ('table', 'params_file', 'bag', 'workdir')}
    options = GraphOptions(
        task=args.task, robot=args.robot, episodes=args.episodes, seed=args.seed,
        mode=args.mode, composed=args.composed, lockstep=not args.realtime,
        isolated=args.isolated, record=args.record, timeout=args.timeout,
        namespace=args.namespace, view=args.view or args.view_wait, view_host=args.view_host,
        view_port=args.view_port, view_wait=args.view_wait, **paths)
    try:
        result = run_graph(options)
    except KeyboardInterrupt:
        print('pulltoy graph: interrupted: every node stopped', file=sys.stderr)
        return 130
    except PulltoyError as error:  # the view's address, refused before anything started
        print(f'pulltoy graph: error: {error}', file=sys.stderr)
        return 2
    except RuntimeError as error:  # a node process exited while the graph was waiting for it
        print(f'pulltoy graph: failed: {error}', file=sys.stderr)
        return 1
    print(result.summary())
    return 0
