"""
What every pulltoy_ros node shares: the Jazzy ``main()``, QoS profiles, and parameters.

``main()`` follows demo_nodes_py on Jazzy (init, build, spin in ``try``, destroy,
``try_shutdown``), with the workarounds of this rclpy build, each named in
:mod:`pulltoy_ros.nodes.rclpy_workarounds` (one: a stop signal ends the spin loop rather
than raise KeyboardInterrupt into a callback), and the params-file checks of
:mod:`pulltoy_ros.nodes.params_files`.

:class:`ParameterNode` declares a node's parameters from a table of :class:`Param` (typed
default, description, check), validates every change in an on-set callback (unknown
names, wrong types, NaN, negative speeds, cross-field checks: the reason comes back to the
caller) and applies accepted ones in a post-set callback.
"""

from __future__ import annotations

from collections import abc
import dataclasses
import faulthandler
import gc
import math
import signal
import sys
from typing import Any, Callable, Iterable, Sequence

from pulltoy_ros.core.errors import ConfigError, PulltoyError, QTableError
from pulltoy_ros.core.robots import DEFAULT_ROBOT, robot_config, ROBOTS
from pulltoy_ros.core.world import UNBOUNDED_FIELDS, WorldConfig
from pulltoy_ros.msgs.cdr_kernels import compile_all_kernels
from pulltoy_ros.nodes import rclpy_workarounds as workarounds
from pulltoy_ros.nodes.params_files import params_files, unknown_overrides, warn_unapplied_files
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

# Latched data (goal poses): late joiners get the last sample (nav2's map profile).
LATCHED_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Episode summaries: few, and wanted by a reader that matches after a short run (a
# monitor, the view, a test's probe): a 92 ms run can end before discovery matches them.
EPISODE_QOS = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
STREAM_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
WARN_PERIOD = 1.0  # s between repeats of one throttled warning


# -- main -------------------------------------------------------------------------------

def report_stacks_on_sigusr1() -> None:
    """Make ``kill -USR1 PID`` print every thread's stack to stderr (the log): where it hangs."""
    faulthandler.register(signal.SIGUSR1, all_threads=True)


def run(node_factories: Sequence[Callable[[], Node]], args: list[str] | None = None) -> int:
    """
    Build the nodes on one executor and spin; the shape of every ``main()``.

    The core's compiled kernels are ready (compiled, or loaded from numba's disk cache)
    before the first node is created, hence before any node is discoverable.

    SIGINT and SIGTERM end the loop (:func:`~pulltoy_ros.nodes.rclpy_workarounds.
    stop_on_signals`): the callback in flight finishes, the nodes are destroyed, the
    context is shut down, exit code 0; a signal while the nodes are built builds no more.

    Several factories make a composed process (all nodes, one executor). A params file
    that sets nothing for a node (no section applies to it) is warned about once. A
    parameter refused at start-up (bad value or type, a name the node does not have in
    its own params-file section or, for a single node, on ``-p``), an unreadable params
    file or a refused file (a Q-table) is logged with its reason and gives exit code 2.
    """
    report_stacks_on_sigusr1()
    command_line = sys.argv if args is None else args
    files = params_files(command_line)
    logger = rclpy.logging.get_logger('pulltoy_ros')
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except rclpy_implementation.RCLError as error:
        logger.error(f'refused to start: {error}')
        return 2
    try:
        # Compile (or load from the disk cache) every kernel before any node exists on
        # the graph, so that no lockstep step ever waits for a compilation. A Ctrl-C
        # meanwhile (a cold compile takes 20 s) is a KeyboardInterrupt: set, not inherited,
        # since a background job starts with SIGINT ignored and stop_on_signals takes
        # SIGINT over anyway, as rclpy's handler did.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        compile_all_kernels(logger.info)
        stop = workarounds.stop_on_signals()
    except KeyboardInterrupt:  # no node to take down yet
        rclpy.try_shutdown()
        return 0
    executor = EventsExecutor()
    nodes: list[Node] = []
    code = 0
    try:
        for factory in node_factories:
            if stop:
                break
            nodes.append(factory())
            executor.add_node(nodes[-1])
            check_start_up(nodes[-1], files, command_line if len(node_factories) == 1 else ())
        workarounds.spin(executor, stop)  # EventsExecutor.spin() runs no callback
    except ExternalShutdownException:  # rclpy.shutdown() elsewhere in the process
        pass
    except (InvalidParameterValueException, InvalidParameterTypeException, PulltoyError) as error:
        text = str(error)
        if files and not isinstance(error, QTableError) and not any(f in text for f in files):
            text += f' (parameters from {", ".join(files)})'
        logger.error(f'refused to start: {text}')
        code = 2
    finally:
        executor.shutdown()
        for node in reversed(nodes):
            node.destroy_node()
        # A node whose constructor raised is not in ``nodes``: its callbacks hold it in a
        # reference cycle, so only the cyclic collector frees it and its rcl handles. Do
        # that now, while the context lives, not at some later allocation or at exit.
        gc.collect()
        rclpy.try_shutdown()
    return code


def check_start_up(node: Node, files: Sequence[str], command_line: Sequence[str] = ()) -> None:
    """Warn about params files that set nothing for ``node``; raise on unknown names."""
    warn_unapplied_files(node, files)
    reason = unknown_overrides(node, files, command_line)
    if reason:
        raise ConfigError(reason)


def main_of(node_class: type[Node]) -> Callable[[list[str] | None], None]:
    """Return the console-script ``main(args=None)`` of a single-node process."""
    def main(args: list[str] | None = None) -> None:
        code = run([node_class], args)
        if code:
            sys.exit(code)
    main.__doc__ = f'Run {node_class.__name__} until Ctrl-C or SIGTERM.'
    return main


def steady_clock() -> Clock:
    """Return a clock for timers that must tick while sim time stands still (lockstep)."""
    return Clock(clock_type=ClockType.STEADY_TIME)


class ListenedPublisher:
    """
    A publisher that knows how many subscriptions it has matched, from its matched events.

    ``listeners`` is kept by the events, not asked of rmw for each message: the lockstep
    nodes check it every step, and the query cost more than the rest of a step's checks.
    """

    def __init__(self, node: Node, msg_type, topic: str, qos: QoSProfile = STREAM_QOS):
        self.publisher = node.create_publisher(
            msg_type, topic, qos, event_callbacks=PublisherEventCallbacks(matched=self._matched))
        self.listeners = self.publisher.get_subscription_count()

    def publish(self, msg) -> None:
        self.publisher.publish(msg)

    def _matched(self, status) -> None:
        self.listeners = status.current_count


class HeldPublisher(ListenedPublisher):
    """
    A publisher that holds its latest message until a subscription has matched it.

    A lockstep loop has exactly one message in flight: published before the writer has
    matched its reader (volatile QoS), it would be lost and the loop would stall.
    """

    def __init__(self, node: Node, msg_type, topic: str, qos: QoSProfile = STREAM_QOS):
        self.held = None
        super().__init__(node, msg_type, topic, qos)

    def publish(self, msg) -> None:
        if self.listeners:
            self.publisher.publish(msg)
        else:
            self.held = msg

    def _matched(self, status) -> None:
        super()._matched(status)
        if self.held is not None and self.listeners:
            msg, self.held = self.held, None
            self.publisher.publish(msg)


# -- parameters -------------------------------------------------------------------------

Check = Callable[[str, Any], 'str | None']


def finite(name: str, value) -> str | None:
    # A remote set gives a double array as array.array, a start-up value as a list.
    values = value if isinstance(value, abc.Sequence) and not isinstance(value, str) else [value]
    if any(isinstance(v, float) and not math.isfinite(v) for v in values):
        return f'{name} must be finite, got {value!r}'
    return None


def non_negative(name: str, value) -> str | None:
    if isinstance(value, float) and math.isnan(value):
        return f'{name} must not be NaN'
    return f'{name} must be >= 0, got {value!r}' if value < 0 else None


def positive_finite(name: str, value) -> str | None:
    return finite(name, value) or (f'{name} must be > 0, got {value!r}' if value <= 0 else None)


def non_negative_finite(name: str, value) -> str | None:
    return finite(name, value) or non_negative(name, value)


def one_of(*choices: str) -> Check:
    def check(name: str, value) -> str | None:
        if value not in choices:
            return f'{name} must be one of {", ".join(choices)}; got {value!r}'
        return None
    return check


def length(count: int) -> Check:
    def check(name: str, value) -> str | None:
        if len(value) != count:
            return f'{name} needs {count} values, got {len(value)}'
        return finite(name, value)
    return check


def any_value(name: str, value) -> str | None:
    return None


@dataclasses.dataclass(frozen=True)
class Param:
    """One parameter: typed default (floats as ``2.0``), description, value check."""

    default: Any
    description: str
    check: Check = any_value


TYPE_NAMES = {
    Parameter.Type.BOOL: 'a bool', Parameter.Type.INTEGER: 'an integer',
    Parameter.Type.DOUBLE: 'a double (write 2.0, not 2)', Parameter.Type.STRING: 'a string',
    Parameter.Type.DOUBLE_ARRAY: 'a list of doubles', Parameter.Type.STRING_ARRAY:
    'a list of strings', Parameter.Type.INTEGER_ARRAY: 'a list of integers',
}


class ParameterNode(Node):
    """
    A node whose parameters come from ``PARAMETERS`` (name -> :class:`Param`).

    Subclasses read ``self.values`` (name -> current value), may override
    :meth:`check_values` for cross-field rules, and :meth:`apply` to react to accepted
    changes after start-up.
    """

    PARAMETERS: dict[str, Param] = {}

    def __init__(self, name: str, **kwargs):
        # Undeclared names reach the on-set callback, which refuses them with a reason.
        kwargs.setdefault('allow_undeclared_parameters', True)
        super().__init__(name, **kwargs)
        self.values: dict[str, Any] = {}
        self._types = {key: Parameter.Type.from_parameter_value(spec.default)
                       for key, spec in self.PARAMETERS.items()}
        self._declared = False
        self.add_on_set_parameters_callback(self._validate)
        for key, spec in self.PARAMETERS.items():
            # Types are checked by _validate, whose reason names the parameter and the fix
            # (rclpy's own check would answer first with "Wrong parameter type").
            descriptor = ParameterDescriptor(name=key, description=spec.description,
                                             dynamic_typing=True)
            default = robot_default(self.values.get('robot'), key, spec.default)
            self.values[key] = self.declare_parameter(key, default, descriptor).value
        # Cross-field rules once every value is known, so the reason names the real culprit.
        reason = self.check_values(self.values)
        if reason:
            raise ConfigError(reason)
        self._declared = True
        self.add_post_set_parameters_callback(self._applied)

    def knows(self, name: str) -> bool:
        """Tell whether ``name`` is one of the node's parameters or rclpy's (``use_sim_time``)."""
        return name in self.PARAMETERS or self.has_parameter(name)

    def unknown_reason(self, name: str) -> str:
        return (f'unknown parameter {name!r}; {self.get_name()} has '
                f'{", ".join(sorted(self.PARAMETERS))}')

    def check_values(self, values: dict[str, Any]) -> str | None:
        """Cross-field validation of a complete candidate set; return a reason to refuse."""
        return None

    def apply(self, names: set[str]) -> None:
        """React to accepted changes of ``names`` (``self.values`` already updated)."""

    def _validate(self, parameters: list[Parameter]) -> SetParametersResult:
        candidate = dict(self.values)
        for parameter in parameters:
            reason = self._reason(parameter)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            if parameter.name in self.PARAMETERS:
                candidate[parameter.name] = parameter.value
        if self._declared:
            reason = self.check_values(candidate)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _reason(self, parameter: Parameter) -> str | None:
        spec = self.PARAMETERS.get(parameter.name)
        if spec is None:
            return None if self.knows(parameter.name) else self.unknown_reason(parameter.name)
        expected = self._types[parameter.name]
        if parameter.type_ != expected:
            return (f'{parameter.name} must be {TYPE_NAMES.get(expected, expected.name)}, '
                    f'got {parameter.value!r}')
        return spec.check(parameter.name, parameter.value)

    def _applied(self, parameters: Iterable[Parameter]) -> None:
        names = {p.name for p in parameters if p.name in self.PARAMETERS}
        if not names or not self._declared:
            return
        for parameter in parameters:
            if parameter.name in names:
                self.values[parameter.name] = parameter.value
        if 'robot' in names:
            # A new robot brings its own constants, but not over values set with it.
            profile = [Parameter(key, value=robot_default(self.values['robot'], key, None))
                       for key in self.PARAMETERS if key in ROBOT_PARAMETERS and key not in names]
            if profile:
                self.set_parameters_atomically(profile)
        self.apply(names)


# -- the world's constants as parameters (sim_node and learner_node share them) -----------

WORLD_CHECKS: dict[str, Check] = {name: non_negative for name in UNBOUNDED_FIELDS}
WORLD_DEFAULTS = WorldConfig()
# Parameters whose default is the chosen robot's: every WorldConfig number, and rate.
ROBOT_PARAMETERS = {f.name for f in dataclasses.fields(WorldConfig)} - {
    'robot', 'control_period'} | {'rate'}


def robot_parameter() -> Param:
    """Return the ``robot`` parameter: the profile the world parameters default to."""
    return Param(DEFAULT_ROBOT, 'robot profile (pulltoy_ros.core.robots); the default of every '
                 'world constant, which may still be set one by one', one_of(*ROBOTS))


def robot_default(robot: str | None, name: str, default: Any) -> Any:
    """Return parameter ``name``'s value for ``robot`` (``default`` if no world constant)."""
    if robot is None or name not in ROBOT_PARAMETERS:
        return default
    config = robot_config(robot)
    if name == 'rate':
        return 1.0 / config.control_period
    return int(config.substeps) if name == 'substeps' else float(getattr(config, name))


def world_parameters() -> dict[str, Param]:
    """
    Return ``robot``, then a :class:`Param` per :class:`WorldConfig` number.

    ``rate`` stands for control_period. The defaults shown are the default robot's; a node
    declares each with the value of the ``robot`` it starts with.
    """
    table = {'robot': robot_parameter()}
    for field in dataclasses.fields(WorldConfig):
        if field.name in ('robot', 'control_period'):
            continue
        default = getattr(WORLD_DEFAULTS, field.name)
        check = WORLD_CHECKS.get(field.name, non_negative_finite)
        table[field.name] = Param(default, f'WorldConfig.{field.name} (SI units)', check)
    table['substeps'] = Param(int(WORLD_DEFAULTS.substeps), 'physics steps per control period',
                              lambda name, value: None if value >= 1 else f'{name} must be >= 1')
    table['rate'] = Param(1.0 / WORLD_DEFAULTS.control_period,
                          'control rate in Hz (one command per 1/rate s)', positive_finite)
    return table


def world_config(values: dict[str, Any]) -> WorldConfig:
    """Return the :class:`WorldConfig` of a node's parameter values; raise ConfigError."""
    fields = {field.name: values[field.name] for field in dataclasses.fields(WorldConfig)
              if field.name in values}
    return WorldConfig(**fields, control_period=1.0 / values['rate'])


def world_config_reason(values: dict[str, Any]) -> str | None:
    """Why ``values`` make no valid WorldConfig, or None."""
    try:
        world_config(values)
    except ConfigError as error:
        return str(error)
    return None
