"""
Session set-up shared by every test directory.

The core's kernels are compiled (or loaded) once before the first test. After a change of
core/kernels.py, or on a clean clone, the first call compiles for a minute or more; inside
a test that time would count against hypothesis deadlines and node start-up timeouts.

Guard of the ``ros`` marker: a test without it may not start DDS, here or in a child.
``-m "not ros"`` is meant to run on a machine without working DDS, so every test that
creates an rclpy context (in this process) or starts a process that imports rclpy must be
marked ``ros``. Without the mark, creating a context fails the test at once, and
``RMW_IMPLEMENTATION`` names an implementation that does not exist, so a child that
imports rclpy exits (rcl exits with 102, naming it) before it could create a participant.
"""

from __future__ import annotations

from pulltoy_ros.msgs.cdr_kernels import compile_all_kernels
import pytest
from rclpy.context import Context

NO_DDS_RMW = 'rmw_none_test_not_marked_ros'


def pytest_sessionstart(session):
    """Compile (or load from numba's disk cache) the kernels before the first test."""
    compile_all_kernels()


@pytest.fixture(autouse=True)
def no_dds_outside_ros_tests(request, monkeypatch):
    if request.node.get_closest_marker('ros') is not None:
        return

    def refuse(*args, **kwargs):
        pytest.fail(f'{request.node.nodeid} creates an rclpy context (DDS) but is not '
                    'marked ros', pytrace=False)

    monkeypatch.setattr(Context, 'init', refuse)
    monkeypatch.setenv('RMW_IMPLEMENTATION', NO_DDS_RMW)


def pytest_collection_modifyitems(items):
    """Give each DDS test one rerun (pytest-rerunfailures); the summary lists every RERUN."""
    for item in items:
        if item.get_closest_marker('ros') is not None:
            item.add_marker(pytest.mark.flaky(reruns=1))


RERUN_REPORT_CHARS = 8000  # the end of a report: the assertion, node logs, captured output
failures_before_rerun: list[tuple[str, str]] = []


def pytest_runtest_logreport(report):
    """Keep the report of each failure that got a rerun: the summary only names the test."""
    if report.outcome == 'rerun':
        captured = ''.join(f'\n--- {name}\n{text}' for name, text in report.sections)
        failures_before_rerun.append((report.nodeid, report.longreprtext + captured))


def pytest_terminal_summary(terminalreporter):
    """Show why each rerun test failed the first time, so that a race stays diagnosable."""
    for nodeid, text in failures_before_rerun:
        terminalreporter.write_sep('_', f'failed before its rerun: {nodeid}')
        terminalreporter.write_line(text[-RERUN_REPORT_CHARS:])
