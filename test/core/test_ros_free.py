"""The core never imports rclpy or ROS messages: it must run without ROS."""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

import pulltoy_ros.core

CORE = Path(pulltoy_ros.core.__file__).parent


def test_every_core_module_imports_without_loading_rclpy_or_ros_messages():
    modules = sorted(f'pulltoy_ros.core.{path.stem}' for path in CORE.glob('*.py')
                     if path.stem != '__init__')
    probe = ('import importlib, sys\n'
             f'for name in {modules!r}:\n'
             '    importlib.import_module(name)\n'
             "ros = sorted(m for m in sys.modules if m.split('.')[0] in "
             "('rclpy', 'geometry_msgs', 'nav_msgs', 'std_msgs', 'builtin_interfaces'))\n"
             'print(ros)\n')
    result = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                            timeout=60, check=True)
    assert result.stdout.strip() == '[]', f'the core loaded {result.stdout.strip()}'
    assert len(modules) >= 10, modules
