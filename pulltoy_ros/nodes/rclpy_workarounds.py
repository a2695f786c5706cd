"""
The workarounds for rclpy 7.1.x (Jazzy, from PyPI) that every node process needs.

:func:`pulltoy_ros.nodes.base.run` is demo_nodes_py's Jazzy ``main()`` but for these. Each
function below carries one comment naming the bug it works around and where that bug is
reported upstream, or that no report was found (searched 22 and 25 Dec 2026):

- :func:`stop_on_signals`: rclpy's own SIGINT / SIGTERM handling.
- :func:`spin`: the executors of this build (EventsExecutor.spin, MultiThreadedExecutor).

The third lives in its own module, :mod:`pulltoy_ros.nodes.params_files`: rcl drops an
undeclared params-file override, or a file no section of which applies, without a word.
No upstream report found; rcl applies params files that way on purpose (rclcpp documents
that an undeclared override does not appear on the node, ros2/rclcpp#1751).
"""

from __future__ import annotations

import signal

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


# Bug: rclpy's handler shuts the context down inside the signal handler (on purpose since
# ros2/rclpy#844), then raises KeyboardInterrupt wherever the main thread is. A callback in
# flight publishes to the dead context ("[FATAL] ... Exception in 'subscriptions' callback:
# ... publisher's context is invalid": about half the stops of a running graph did;
# the same traceback is ros-visualization/interactive_markers#88) or is cut off inside
# (the sim's reset service); a signal while the nodes are built makes the next create_*
# raise RCLError (downstream: splintered-reality/py_trees_ros#185, pointing at
# ros2/rclpy#1077); a second one during destroy_node raised inside rclpy and left Fast DDS's
# shared-memory files in /dev/shm (eProsima/Fast-DDS#2790).
def stop_on_signals() -> list[int]:
    """
    Take SIGINT and SIGTERM over: return the list that the first signal's number goes to.

    For a process whose rclpy.init had ``signal_handler_options=SignalHandlerOptions.NO``.
    A signal only asks the loop to end: the callback in flight finishes, the nodes are
    destroyed and the context is shut down in order. A list, not a threading.Event: a
    handler runs between two bytecodes of the main thread, perhaps inside the handler of
    the signal before, and Event.set takes a lock that that one may hold (the recorder hung
    so, its bag never finished). The first signal makes the process ignore the next ones
    (SIG_IGN): a second Ctrl-C (the bring-up sends two) changes nothing while it cleans up,
    nor during Python's finalization, which puts a function handler back to the default
    (which kills) but leaves SIG_IGN in place.
    """
    signalled: list[int] = []

    def on_signal(number: int, _frame) -> None:
        signalled.append(number)
        for each in STOP_SIGNALS:
            signal.signal(each, signal.SIG_IGN)

    for number in STOP_SIGNALS:
        signal.signal(number, on_signal)
    return signalled


# Bug: EventsExecutor.spin() spins at 100 % CPU, runs no callback and ignores signals,
# while spin_once() on the same executor works and is the fastest loop here; no upstream
# report found (rclpy's EventsExecutor came in with ros2/rclpy#1391). The other executor
# with a spin() that works, MultiThreadedExecutor, stalls on topics (about 6 round trips a
# second): ros2/rclpy#1452 (far slower than the single-threaded one, on Jazzy), fixed by
# ros2/rclpy#1547 (Nov 2025).
def spin(executor, stop: list[int]) -> None:
    """
    Spin until ``stop`` (from :func:`stop_on_signals`) holds a signal.

    A list's truth between callbacks, not ``rclpy.ok()``: that costs 5 us a call, more than a
    lockstep node's own work. An idle spin_once returns within its 0.1 s timeout, and the
    signal's handler runs when it does.
    """
    while not stop:
        executor.spin_once(timeout_sec=0.1)
