"""
Compiling the kernels of :mod:`pulltoy_ros.core.kernels`, or loading them from the cache.

numba compiles a kernel at its first call and, with ``cache=True``, keeps the machine code
on disk (``pulltoy_ros/core/__pycache__``, or numba's user cache for a read-only install),
valid until ``kernels.py`` changes. :func:`compile_kernels` calls every kernel once on
small inputs of the run-time types: it compiles the lot after a change (about a minute on
an idle machine, and says so, with the time) and otherwise loads it in a fraction of a
second. The nodes call it before they create themselves on the graph, the test session
before its first test, the set-up (``make``) once after installing; the nodes' own kernels
(:mod:`pulltoy_ros.msgs.cdr_kernels`, above the core) come in through its ``also``, which
``cdr_kernels.compile_all_kernels`` passes for them.
"""

from __future__ import annotations

import sys
import time
from typing import Callable, Sequence

from numba.core import event as numba_event
import numpy as np

from pulltoy_ros.core import kernels


def call_every_kernel() -> None:
    """Call every kernel once on small inputs of the run-time types (compiles or loads)."""
    k = kernels
    n = 2
    state = np.zeros((k.STATE_SIZE, n))
    state[k.BALL_X] = 0.3
    scored = np.zeros(n, dtype=np.int8)
    heading = np.zeros((2, n))
    heading_yaw = np.full(n, np.nan)
    p = np.zeros(k.PHYSICS_SIZE)
    p[[k.P_HALF_LENGTH, k.P_HALF_WIDTH, k.P_MAX_SPEED, k.P_SUBSTEPS, k.P_TURN_LIMIT]] = 1.0
    o = np.zeros(k.O_EDGES + 2)
    o[[k.O_BALL_EDGES, k.O_GOAL_EDGES]] = 1.0
    r = np.zeros(k.REWARDS_SIZE)
    r[k.R_TIME_LIMIT] = 1.0
    scratch = np.zeros((k.SCRATCH_ROWS, n))
    k.step_worlds(state, scored, heading, heading_yaw, p, scratch, np.zeros((2, n)))
    k.refresh_headings(state, heading, heading_yaw)
    index = np.zeros(n, dtype=np.int64)
    k.place_starts(state, index.copy(), np.ones((7, n)), np.ones(7), k.START_DEFENSE, 1.0, 0.1)
    features = np.zeros((4, n))
    observed = np.zeros((k.OBSERVED_ROWS, n))
    k.observe_worlds(state, heading, heading_yaw, o, index, observed, features)
    k.angle_bins_of(features[0], features[1], index)
    k.distance_rings(features[0], o[k.O_EDGES:], index)
    flags = np.zeros(n, dtype=np.bool_)
    k.rewards_worlds(state, heading, heading_yaw, o, r, features[:2].copy(), flags,
                     np.zeros((3, n)))
    values = np.zeros(n)
    k.pulltoy_batch(values, values, values.copy(), values.copy())
    k.pulltoy_angle(0.1, 1.0)
    k.angle_command(0.1, False, 1.0, 1.0, 0.075, 1.2)
    k.unit_vectors(values, np.zeros((2, n)))
    k.quaternion_yaws(values, values, values, values, values.copy())
    k.quaternion_yaw(0.0, 0.0, 0.0, 1.0)
    k.action_wheels_worlds(state, heading, heading_yaw, o, np.zeros((2, k.ACTION_COLUMNS)),
                           index, 1.0, np.zeros((2, n)))
    table = np.zeros((2, 4))
    sums = np.zeros(table.size)
    counts = np.zeros(table.size, dtype=np.int64)
    states = np.zeros(n, dtype=np.int64)
    # qlearning passes the action-major table's transpose (F order), the trainer its own
    # state-major copy (C order).
    k.choose_actions(table.T, states, values, states, 0.0, states.copy())
    k.greedy_columns(table.T, states, states.copy(), flags.copy())
    k.td_errors(table.T, states, states, values, states, flags, values, values.copy())
    k.apply_td(table.T, states, states, values, 0.1, sums, counts)
    ints = np.zeros((k.INT_ROWS, n), dtype=np.int64)
    floats = np.zeros((k.FLOAT_ROWS, n))
    k.train_step(state, scored, heading, heading_yaw, p, scratch, ints, floats, observed,
                 table, sums, counts, np.zeros((k.STATE_SIZE, 2 * n)), 0, o, r,
                 np.zeros((2, k.ACTION_COLUMNS)), np.zeros(3))
    k.decide(table, ints, floats, 0, values, states, 0.0)
    # The learner node's every step (core.agent): world 0 of the arrays above, as columns.
    k.agent_step(state[:, :1].copy(), heading[:, :1].copy(), heading_yaw[:1].copy(), o, r,
                 table.T, ints[:, :1].copy(), floats[:, :1].copy(), 0.9, 0.1, False, True)


class CompileNotice(numba_event.Listener):
    """Tells ``say`` once, when numba starts its first compilation (not on cache loads)."""

    def __init__(self, say: Callable[[str], None]):
        self.say = say
        self.compiled = False

    def on_start(self, event):
        if not self.compiled:
            self.compiled = True
            self.say('pulltoy_ros: compiling the kernels (first run after a change of their '
                     'source, pulltoy_ros/core/kernels.py or msgs/cdr_kernels.py; numba caches '
                     'them on disk)...')

    def on_end(self, event):
        """Nothing to say at the end of each function; announce_compilation sums up."""


def announce_compilation(say: Callable[[str], None], call: Callable[[], object]) -> float:
    """Run ``call``; if numba compiled anything meanwhile, tell ``say`` before and after."""
    notice = CompileNotice(say)
    began = time.perf_counter()
    with numba_event.install_listener('numba:compile', notice):
        call()
    seconds = time.perf_counter() - began
    if notice.compiled:
        say(f'pulltoy_ros: compiled the kernels in {seconds:.1f} s')
    return seconds


_ready: set[Callable[[], None]] = set()


def compile_kernels(log: Callable[[str], None] | None = None,
                    also: Sequence[Callable[[], None]] = ()) -> float:
    """
    Compile or load every kernel; return the seconds it took (0 once all are ready).

    ``also``: the ``call_every_kernel`` of kernel modules above the core (the nodes' own,
    :mod:`pulltoy_ros.msgs.cdr_kernels`). ``log`` (default: a line on stderr) hears of a
    compilation, never of a cache load.
    """
    calls = [call for call in (call_every_kernel, *also) if call not in _ready]
    if not calls:
        return 0.0
    seconds = announce_compilation(
        log or (lambda text: print(text, file=sys.stderr, flush=True)),
        lambda: [call() for call in calls])
    _ready.update(calls)
    return seconds
