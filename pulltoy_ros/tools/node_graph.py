"""
Run ROS 2 node processes in a DDS domain and watch them from an in-process probe node.

:class:`NodeGraph` is what ``pulltoy graph`` (:mod:`pulltoy_ros.tools.bringup`) runs on:
it leases a free ``ROS_DOMAIN_ID`` (or uses the caller's), starts node processes with
``--ros-args``, owns a *probe* node (its own rclpy context) that waits for nodes,
collects messages and calls services, and on exit stops every process (SIGINT, then
SIGKILL after a timeout) and removes the Fast DDS shared-memory files of any process it
had to kill. The tests' :class:`pulltoy_ros.testing.RosGraph` is a NodeGraph with the
probe's publishing and parameter calls on top.

Every wait has a timeout and raises :class:`GraphTimeout` (a ``TimeoutError``) naming
what did not happen, with the tail of each process's log; nothing sleeps a fixed time.
"""

from __future__ import annotations

import contextlib
import fcntl
import math
import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any, Callable, Iterator, Sequence

from pulltoy_ros.msgs.cdr_kernels import compile_all_kernels
from pulltoy_ros.nodes.recorder_node import DRAIN_LIMIT
import rclpy
from rclpy.context import Context
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions

PACKAGE_MODULE = 'pulltoy_ros.nodes'
# What the graph waits after SIGINT before it kills: a recorder may drain its queues for up to
# DRAIN_LIMIT s, then writes the bag's summary; killed, it leaves a bag without a footer.
STOP_TIMEOUT = DRAIN_LIMIT + 5.0
STACKS_WAIT = 1.0  # s for a hung node to print its stacks (SIGUSR1) before the kill
PROFILE_FILE = Path(__file__).with_name('fast_discovery.xml')
DOMAIN_RANGE = range(20, 100)  # the ids that are safe on Linux with Fast DDS's port formula
LOCK_DIR = Path(tempfile.gettempdir())
# s a node process may take to come up: importing rclpy and numpy costs about 1 CPU-second,
# which took 20 s of wall time on this 2-core machine with a load of 10 or more.
START_TIMEOUT = 60.0
RESEND_AFTER = 1.0  # s without an answer before a request is sent again (see NodeGraph.call)


class GraphTimeout(TimeoutError):
    """A wait for the graph ran out; the message says what was awaited."""


# -- domain isolation -------------------------------------------------------------------

class DomainLease:
    """
    An exclusive ``ROS_DOMAIN_ID``, held by an ``fcntl`` lock on ``/tmp`` until released.

    The lock dies with the process, so a crashed test run never leaks its domain; parallel
    pytest runs (any user, any checkout) each get a different id.
    """

    def __init__(self, domain_id: int, lock_file):
        self.domain_id = domain_id
        self._lock_file = lock_file

    def release(self) -> None:
        if self._lock_file is not None:
            self._lock_file.close()
            self._lock_file = None

    def __enter__(self) -> DomainLease:
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def allocate_domain(domains: Sequence[int] = DOMAIN_RANGE) -> DomainLease:
    """Lease the first free domain id of ``domains``; raise if every one is taken."""
    start = os.getpid() % len(domains)  # spread concurrent runs so they rarely contend
    for offset in range(len(domains)):
        domain_id = domains[(start + offset) % len(domains)]
        path = LOCK_DIR / f'pulltoy_ros_domain_{domain_id}.lock'
        lock_file = open(path, 'a')  # noqa: SIM115 - held open for the lease's lifetime
        try:
            fcntl.flock(lock_file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock_file.close()
            continue
        return DomainLease(domain_id, lock_file)
    raise RuntimeError(f'no free ROS_DOMAIN_ID in {domains.start}..{domains[-1]} '
                       f'(lock files {LOCK_DIR}/pulltoy_ros_domain_*.lock)')


def ros_environment(domain_id: int, base: dict[str, str] | None = None) -> dict[str, str]:
    """Return ``base`` (default ``os.environ``) set up for an isolated, localhost-only domain."""
    env = dict(os.environ if base is None else base)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(PROFILE_FILE)
    env.setdefault('RCUTILS_LOGGING_BUFFERED_STREAM', '0')
    env['PYTHONUNBUFFERED'] = '1'
    return env


@contextlib.contextmanager
def environment_applied(env: dict[str, str]) -> Iterator[None]:
    """Apply the ROS variables of ``env`` to this process (for an in-process rclpy context)."""
    names = ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'FASTRTPS_DEFAULT_PROFILES_FILE')
    saved = {name: os.environ.get(name) for name in names}
    for name in names:
        if name in env:
            os.environ[name] = env[name]
        else:
            os.environ.pop(name, None)
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def clean_shared_memory() -> None:
    """Remove Fast DDS shared-memory files whose owner died (``fastdds shm clean``)."""
    script = Path(sys.prefix) / 'tools' / 'fastdds' / 'fastdds.py'
    if script.exists():
        command = [sys.executable, str(script), 'shm', 'clean']
    elif shutil.which('fastdds'):
        command = ['fastdds', 'shm', 'clean']
    else:
        return
    subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   check=False, timeout=30)


SHM_DIR = Path('/dev/shm')
FASTDDS_SHM = re.compile(r'^(sem\.)?(fastrtps|fast_datasharing|fastdds)')
# Ports below 7400 (the RTPS base of domain 0) are shared by every domain on the machine.
SHARED_PORT = re.compile(r'^(sem\.)?fastrtps_port7[0-3]\d\d(_el|_mutex)?$')
PORT_FILE = re.compile(r'^(sem\.)?fastrtps_port(\d+)(_el|_mutex)?$')


def shm_files_in_use(pids: set[int] | None = None) -> set[str]:
    """
    Fast DDS files in /dev/shm that ``pids`` (default: any process) have open or mapped.

    The ports every domain shares (below 7400) are left out: they outlive any one run.
    """
    return {name for name in _shm_files_open(pids)
            if FASTDDS_SHM.match(name) and not SHARED_PORT.match(name)}


def _shm_files_open(pids: set[int] | None) -> set[str]:
    used: set[str] = set()
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or (pids is not None and int(entry.name) not in pids):
            continue
        try:
            for fd in (entry / 'fd').iterdir():
                target = os.readlink(fd)
                if target.startswith(f'{SHM_DIR}/'):
                    used.add(target[len(f'{SHM_DIR}/'):].split(' ')[0])
            for line in (entry / 'maps').read_text().splitlines():
                if f'{SHM_DIR}/' in line:
                    used.add(line.split(f'{SHM_DIR}/', 1)[1].split(' ')[0])
        except OSError:
            continue
    return used


ORPHAN_AGE = 5.0  # s: a participant maps the port it creates within milliseconds


def remove_orphaned_ports(domain_id: int) -> list[str]:
    """
    Remove Fast DDS port files that no process uses and whose lock is gone.

    When peers shut down at the same moment, or are killed, a port can outlive every
    participant without its ``_el`` lock file; ``fastdds shm clean`` goes by that lock and
    leaves such a port. Ports of ``domain_id`` (7400 + 250 d to 7649 + 250 d) go as soon as
    they are orphaned. The ports below 7400 that every domain shares go once they are also
    older than ``ORPHAN_AGE`` (so that a participant of another run, starting now, keeps
    its new port): orphaned ones made later runs lose messages (2 of 6 runs of the replay
    and resume tests failed with 24 of them in /dev/shm, none of 12 without).
    """
    low = 7400 + 250 * domain_id
    ports: dict[int, list[Path]] = {}
    for path in SHM_DIR.glob('*fastrtps_port*'):
        match = PORT_FILE.match(path.name)
        if match and (low <= int(match[2]) < low + 250 or SHARED_PORT.match(path.name)):
            ports.setdefault(int(match[2]), []).append(path)
    if not ports:
        return []
    in_use = _shm_files_open(None)
    removed = []
    for port, files in ports.items():
        names = {path.name for path in files}
        if names & in_use or any(name.endswith('_el') for name in names):
            continue
        shared = not low <= port < low + 250
        if shared and not all(_older_than(path, ORPHAN_AGE) for path in files):
            continue
        for path in files:
            path.unlink(missing_ok=True)
            removed.append(path.name)
    return removed


def _older_than(path: Path, seconds: float) -> bool:
    try:
        return time.time() - path.stat().st_mtime > seconds
    except OSError:
        return False


# -- processes --------------------------------------------------------------------------

def node_command(executable: str) -> list[str]:
    """
    Command line that starts ``executable``.

    The console script next to this interpreter (a venv's ``bin/``) if it exists, else
    ``python -m pulltoy_ros.nodes.<executable>``; a dotted name is run as a module.
    """
    if '.' in executable:
        return [sys.executable, '-m', executable]
    script = Path(sys.executable).parent / executable
    if script.exists():
        return [str(script)]
    return [sys.executable, '-m', f'{PACKAGE_MODULE}.{executable}']


def format_parameter(value: Any) -> str:
    """Render a parameter value for ``-p name:=value`` (floats always with a point)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value).lower().replace('inf', '.inf').replace('nan', '.nan')
        text = repr(value)
        return text if ('.' in text or 'e' in text) else text + '.0'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(format_parameter(item) for item in value) + ']'
    return str(value)


def ros_arguments(name: str | None = None, params: dict[str, Any] | None = None,
                  params_file: str | os.PathLike | None = None,
                  remaps: dict[str, str] | None = None,
                  log_level: str | None = None, namespace: str = '') -> list[str]:
    """Build a ``--ros-args`` list: node name, namespace, params file, ``-p`` values, remaps."""
    args = ['--ros-args']
    if name:
        args += ['-r', f'__node:={name}']
    if namespace:
        args += ['-r', f'__ns:={namespace}']
    if params_file:
        args += ['--params-file', str(params_file)]
    for key, value in (params or {}).items():
        args += ['-p', f'{key}:={format_parameter(value)}']
    for source, target in (remaps or {}).items():
        args += ['-r', f'{source}:={target}']
    if log_level:
        args += ['--log-level', log_level]
    return args


class NodeProcess:
    """One child process; its stdout and stderr go to ``log_path``."""

    def __init__(self, name: str, command: list[str], env: dict[str, str], log_path: Path):
        self.name = name
        self.command = command
        self.log_path = log_path
        self._log = open(log_path, 'wb')  # noqa: SIM115 - closed in stop()
        self.popen = subprocess.Popen(command, env=env, stdout=self._log,
                                      stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        self.killed = False

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def running(self) -> bool:
        return self.popen.poll() is None

    def log(self, tail: int = 4000) -> str:
        """Return the last ``tail`` characters the process printed."""
        try:
            return self.log_path.read_text(errors='replace')[-tail:]
        except OSError:
            return ''

    def interrupt(self, sig: int = signal.SIGINT) -> None:
        if self.running():
            self.popen.send_signal(sig)

    def stop(self, timeout: float = STOP_TIMEOUT) -> int:
        """SIGINT; after ``timeout`` s SIGUSR1 (a node logs its stacks), then SIGKILL."""
        self.interrupt()
        try:
            self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self.killed = True
            self.popen.send_signal(signal.SIGUSR1)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.popen.wait(STACKS_WAIT)
            self.popen.kill()
            self.popen.wait()
        self._log.close()
        return self.popen.returncode


def stop_processes(processes: Sequence[NodeProcess], timeout: float = STOP_TIMEOUT) -> bool:
    """Interrupt all at once, wait, kill stragglers (saying so); True if any had to be killed."""
    for process in processes:
        process.interrupt()
    deadline = time.monotonic() + timeout
    for process in processes:
        process.stop(max(deadline - time.monotonic(), 0.01))
    killed = [process for process in processes if process.killed]
    for process in killed:
        print(f'{process.name} did not stop within {timeout:g} s of SIGINT: killed; the end '
              f'of its log {process.log_path}:\n{process.log(3000)}', file=sys.stderr)
    if killed:
        clean_shared_memory()
    return bool(killed)


# -- the probe --------------------------------------------------------------------------

class Collector:
    """
    Messages received on one topic, in arrival order.

    With ``skip_repeats`` a message equal to the one before is dropped: the copy of a
    state that a lockstep sim_node sent again because nobody answered it.
    """

    def __init__(self, graph: NodeGraph, topic: str, skip_repeats: bool = False):
        self.graph = graph
        self.topic = topic
        self.skip_repeats = skip_repeats
        self.messages: list[Any] = []
        self.subscription = None

    def __call__(self, msg) -> None:
        if not (self.skip_repeats and self.messages and msg == self.messages[-1]):
            self.messages.append(msg)

    def __len__(self) -> int:
        return len(self.messages)

    @property
    def last(self):
        return self.messages[-1] if self.messages else None

    def clear(self) -> None:
        self.messages.clear()

    def wait_for(self, count: int = 1, timeout: float = 10.0) -> list[Any]:
        """Spin until ``count`` messages arrived; return them all."""
        self.graph.spin_until(lambda: len(self.messages) >= count, timeout,
                              f'{count} message(s) on {self.topic} (got {len(self.messages)})')
        return self.messages


class NodeGraph:
    """
    A domain with node processes and a probe node; use as a context manager.

    ``NodeGraph()`` leases its own isolated domain; pass ``lease`` to share one (the
    pytest fixture shares one per test session). ``workdir`` receives the process logs.
    ``env`` replaces the isolated environment of :func:`ros_environment` (the bring-up
    runs in the user's).
    ``namespace`` is the probe's (relative names resolve in it) and the default of
    :meth:`start`.
    """

    def __init__(self, lease: DomainLease | None = None, workdir: str | os.PathLike | None = None,
                 probe_name: str = 'pulltoy_probe', env: dict[str, str] | None = None,
                 namespace: str = ''):
        self._own_lease = lease is None
        self.lease = lease or allocate_domain()
        self.domain_id = self.lease.domain_id
        self.env = env if env is not None else ros_environment(self.domain_id)
        self._tmp = None if workdir else tempfile.TemporaryDirectory(prefix='pulltoy_graph_')
        self.workdir = Path(workdir or self._tmp.name)
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.env['ROS_LOG_DIR'] = str(self.workdir / 'ros_log')
        self.processes: list[NodeProcess] = []
        self._probe_name = probe_name
        self.namespace = namespace
        self._clients: dict[tuple[Any, str], Any] = {}
        self._env_guard = None
        self.context: Context | None = None
        self.node: Node | None = None
        self.executor = None
        self._in_executor = False   # the main thread is inside executor.spin_once
        self._stop_pending = False  # a stop signal came meanwhile (stop_signal)

    # -- lifecycle ----------------------------------------------------------------------

    def __enter__(self) -> NodeGraph:
        # Compile the kernels (or load numba's cache) here, once, before any node process
        # starts: on a clean clone or after a change of their source each node would
        # otherwise compile them itself, all at once, inside its start-up wait.
        compile_all_kernels()
        remove_orphaned_ports(self.domain_id)  # left by killed processes of earlier runs
        self._env_guard = environment_applied(self.env)
        self._env_guard.__enter__()
        self.context = Context()
        # No rclpy signal handlers: Ctrl-C stays a KeyboardInterrupt of the caller.
        rclpy.init(context=self.context, domain_id=self.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(self._probe_name, namespace=self.namespace,
                                      context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Stop every process, destroy the probe, release the domain (idempotent)."""
        stop_processes([p for p in self.processes if p.returncode is None])
        self.processes.clear()
        if self.node is not None:
            self.executor.shutdown()
            self.node.destroy_node()
            self.node = None
            rclpy.try_shutdown(context=self.context)
        remove_orphaned_ports(self.domain_id)
        if self._env_guard is not None:
            self._env_guard.__exit__(None, None, None)
            self._env_guard = None
        if self._own_lease:
            self.lease.release()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    # -- processes ----------------------------------------------------------------------

    def start(self, executable: str, *, name: str | None = None,
              params: dict[str, Any] | None = None,
              params_file: str | os.PathLike | None = None,
              remaps: dict[str, str] | None = None, args: Sequence[str] = (),
              log_level: str | None = None, wait: bool = True,
              timeout: float = START_TIMEOUT, namespace: str | None = None) -> NodeProcess:
        """
        Start a node process in this domain.

        ``executable`` is a console script / ``pulltoy_ros.nodes`` module name (``sim_node``)
        or a dotted module. ``args`` go before ``--ros-args``. ``namespace`` (default: the
        graph's) becomes ``-r __ns:=``. With ``wait`` (default) this returns once the node
        ``name`` (default ``executable``) is visible in the graph, in that namespace.
        """
        node_name = name or executable.rsplit('.', 1)[-1]
        namespace = self.namespace if namespace is None else namespace
        command = node_command(executable) + list(args) + ros_arguments(
            name, params, params_file, remaps, log_level, namespace)
        log_path = self.workdir / f'{node_name}.{len(self.processes)}.log'
        process = NodeProcess(node_name, command, self.env, log_path)
        self.processes.append(process)
        if wait:
            self.wait_for_node(node_name, timeout, namespace or None)
        return process

    def stop(self, process: NodeProcess, timeout: float = STOP_TIMEOUT) -> int:
        """Stop one process (SIGINT, SIGKILL after ``timeout``); return its exit code."""
        code = process.stop(timeout)
        if process.killed:
            clean_shared_memory()
        return code

    # -- waiting ------------------------------------------------------------------------

    def spin_once(self, timeout: float = 0.01) -> None:
        self._in_executor = True
        try:
            self.executor.spin_once(timeout_sec=timeout)
        finally:
            self._in_executor = False
        if self._stop_pending:
            self._stop_pending = False
            raise KeyboardInterrupt

    def stop_signal(self, signum, frame) -> None:
        """
        Handle SIGINT / SIGTERM: raise KeyboardInterrupt, but never inside the executor.

        A signal handler runs wherever the main thread is; inside ``spin_once`` that is
        rclpy's C++ handing a message to a Python callback, and an exception raised there
        came out as pybind11's "Unable to convert call argument" (a bring-up stopped by
        SIGTERM then exited 1, clean-clone runs). There it waits until ``spin_once`` returns.
        """
        if self._in_executor:
            self._stop_pending = True
        else:
            raise KeyboardInterrupt

    def spin_until(self, predicate: Callable[[], bool], timeout: float, what: str) -> None:
        """Spin the probe until ``predicate()`` holds; raise :class:`GraphTimeout` after."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise GraphTimeout(f'timed out after {timeout} s waiting for {what}'
                                   + self._process_report())
            dead = [p for p in self.processes if p.returncode not in (None, 0)]
            if dead:
                raise RuntimeError(f'while waiting for {what}: process {dead[0].name} exited '
                                   f'with {dead[0].returncode}' + self._process_report())
            self.spin_once(0.005)

    def spin_for(self, seconds: float) -> None:
        """Keep spinning the probe for ``seconds`` (to observe that nothing happens)."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.spin_once(min(0.01, max(deadline - time.monotonic(), 0)))

    def _process_report(self) -> str:
        lines = []
        for process in self.processes:
            state = 'running' if process.running() else f'exit {process.returncode}'
            lines.append(f'\n--- {process.name} ({state}) {process.log_path}:\n'
                         f'{process.log(1500)}')
        return ''.join(lines)

    def wait_for_node(self, name: str, timeout: float = START_TIMEOUT,
                      namespace: str | None = None) -> None:
        """Wait until a node called ``name`` is in the graph (in ``namespace``, or any)."""
        if namespace is None:
            self.spin_until(lambda: name in self.node.get_node_names(), timeout,
                            f'node {name}')
            return
        wanted = (name, '/' + namespace.strip('/'))
        self.spin_until(lambda: wanted in self.node.get_node_names_and_namespaces(), timeout,
                        f'node {wanted[1].rstrip("/")}/{name}')

    # -- topics -------------------------------------------------------------------------

    def collect(self, topic: str, msg_type, qos: QoSProfile | int = 10,
                publishers: int = 1, timeout: float = 10.0, raw: bool = False,
                skip_repeats: bool = False) -> Collector:
        """
        Subscribe to ``topic`` and return a :class:`Collector` of what arrives.

        Waits until the subscription has matched ``publishers`` publishers (0 to skip).
        """
        collector = Collector(self, topic, skip_repeats)
        subscription = self.node.create_subscription(msg_type, topic, collector, qos, raw=raw)
        collector.subscription = subscription
        if publishers:
            self.spin_until(lambda: subscription.get_publisher_count() >= publishers, timeout,
                            f'{publishers} publisher(s) matching our subscription on {topic}')
        return collector

    # -- services and parameters ----------------------------------------------------------

    def call(self, srv_type, name: str, request=None, timeout: float = 10.0,
             resend: bool = True):
        """
        Call service ``name`` and return its response (spinning, never blocking).

        The probe keeps one client per service. A new client is ready as soon as it knows
        the server, which may not know the client's reply reader yet: rmw_fastrtps waits
        for that match only 100 ms (the reply writer's max_blocking_time), then drops the
        reply without a word (ros2/rmw_fastrtps#842). A client made for every call lost
        about one reply in a few thousand here and hung the caller; a kept client is
        matched from its first answer on. Its first request (or the first to a restarted
        server) can still be lost, so an unanswered request is sent again every
        ``RESEND_AFTER`` s; give ``resend=False`` for one that must not run twice.
        """
        key = (srv_type, self.node.resolve_service_name(name))
        if key not in self._clients:
            self._clients[key] = self.node.create_client(srv_type, name)
        client = self._clients[key]
        self.spin_until(client.service_is_ready, timeout, f'service {name}')
        request = request if request is not None else srv_type.Request()
        deadline = time.monotonic() + timeout
        sent = 0
        while time.monotonic() < deadline:
            future = client.call_async(request)
            sent += 1
            patience = min(RESEND_AFTER if resend else timeout, deadline - time.monotonic())
            try:
                self.spin_until(future.done, max(patience, 0.0), f'response of service {name}')
                return future.result()
            except GraphTimeout:
                client.remove_pending_request(future)
        raise GraphTimeout(f'timed out after {timeout} s waiting for the response of service '
                           f'{name} ({sent} request(s) sent)' + self._process_report())

    def sync_with(self, node_name: str, timeout: float = 10.0) -> None:
        """
        Wait until ``node_name`` has matched every reader the probe created so far.

        A subscription seeing a publisher (``collect``) is only the reader's half of the
        match: the remote writer may not know the reader yet, and a volatile sample written
        in between is lost. A service round trip closes the gap: the probe announces its
        readers in order, so a node that answers the (later) client's reader has matched
        the earlier ones too.
        """
        self.get_parameters(node_name, ['use_sim_time'], timeout)

    def get_parameters(self, node_name: str, names: Sequence[str],
                       timeout: float = 10.0) -> dict[str, Any]:
        """Return the values of remote parameters ``names`` as Python values."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        request = GetParameters.Request(names=list(names))
        response = self.call(GetParameters, f'{node_name}/get_parameters', request, timeout)
        return {name: parameter_value_to_python(value)
                for name, value in zip(names, response.values)}
