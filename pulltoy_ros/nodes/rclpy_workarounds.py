"""
The workarounds for rclpy 7.1.x (Jazzy, from PyPI) that every node process needs.

:func:`pulltoy_ros.nodes.base.run` is demo_nodes_py's Jazzy ``main()`` but for these. Each
function below carries one comment naming the bug it works around and where that bug is
reported upstream, or that no report was found (searched 22 Dec 2026):

- :func:`spin`: the executors of this build (EventsExecutor.spin, MultiThreadedExecutor).
- :func:`stopped_while_building`: a stop signal while the nodes are being built.
- :func:`ignore_stop_signals`: a second stop signal during the clean-up.

The fourth lives in its own module, :mod:`pulltoy_ros.nodes.params_files`: rcl drops an
undeclared params-file override, or a file no section of which applies, without a word.
No upstream report found; rcl applies params files that way on purpose (rclcpp documents
that an undeclared override does not appear on the node, ros2/rclcpp#1751).
"""

from __future__ import annotations

import signal
import threading

import rclpy
from rclpy.exceptions import NotInitializedException
from rclpy.impl.implementation_singleton import rclpy_implementation


# Bug: EventsExecutor.spin() spins at 100 % CPU, runs no callback and ignores signals,
# while spin_once() on the same executor works and is the fastest loop here; no upstream
# report found (rclpy's EventsExecutor came in with ros2/rclpy#1391). The other executor
# with a spin() that works, MultiThreadedExecutor, stalls on topics (about 6 round trips a
# second): ros2/rclpy#1452 (far slower than the single-threaded one, on Jazzy), fixed by
# ros2/rclpy#1547 (Nov 2025).
def spin(executor) -> None:
    """
    Spin until shutdown with the loop that works (and is fastest) in this rclpy build.

    No ``rclpy.ok()`` between callbacks: it costs 5 us a call, more than a lockstep node's
    own work, and spin_once ends the loop itself, raising KeyboardInterrupt (SIGINT) or
    ExternalShutdownException (SIGTERM, a shutdown elsewhere) within a millisecond, even
    while it waits (probed 22 Dec 2026).
    """
    while True:
        executor.spin_once(timeout_sec=0.1)


# Bug: rclpy's signal handler shuts the context down from its own thread (on purpose since
# ros2/rclpy#844), so a Ctrl-C / SIGTERM while the nodes are being built makes the next
# create_* raise RCLError ("context is invalid") or NotInitializedException instead of
# KeyboardInterrupt. No rclpy report of it as a bug found; the same traceback downstream
# is splintered-reality/py_trees_ros#185 (which points at ros2/rclpy#1077), and
# ros2/rclpy#1287 describes the context shut down before user code sees the signal.
def stopped_while_building(error: Exception) -> bool:
    """Tell whether ``error`` from building a node is a stop signal's doing (not a bug)."""
    return (isinstance(error, (rclpy_implementation.RCLError, NotInitializedException))
            and not rclpy.ok())


# Bug: a second Ctrl-C / SIGTERM during destroy_node raises KeyboardInterrupt inside rclpy
# (the same traceback: ros-tooling/topic_tools#104), and the process ends before Fast DDS
# removes its shared-memory files from /dev/shm; they pile up as after a SIGKILL
# (eProsima/Fast-DDS#2790; eProsima/Fast-DDS#2377: once no process sharing them lives on,
# only `fastdds shm clean` removes them). base.run calls this again after
# rclpy.try_shutdown in case the shutdown reset the handlers (rclpy.shutdown() uninstalls
# rclpy's); this build's try_shutdown left SIG_IGN in place in a probe (SIGINT and
# SIGTERM, 22 Dec 2026).
def ignore_stop_signals() -> None:
    """Let a second Ctrl-C / SIGTERM (a user's, or a supervisor's) not cut the clean-up short."""
    if threading.current_thread() is threading.main_thread():
        for number in (signal.SIGINT, signal.SIGTERM):
            signal.signal(number, signal.SIG_IGN)
