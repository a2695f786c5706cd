"""``colcon build`` lays the package out so that ``ros2 run pulltoy_ros <exe>`` finds it."""

from __future__ import annotations

from pathlib import Path
import shutil
import subprocess
import sys

import pytest

REPO = Path(__file__).parents[2]
PACKAGE_FILES = ['package.xml', 'setup.py', 'setup.cfg', 'resource', 'pulltoy_ros', 'config']
EXECUTABLES = ['sim_node', 'pulltoy_node', 'learner_node']
LOOKUP = """
import os, sys
from ament_index_python.packages import get_package_prefix, get_package_share_directory
prefix = get_package_prefix('pulltoy_ros')
for exe in sys.argv[1:]:
    path = os.path.join(prefix, 'lib', 'pulltoy_ros', exe)
    print(path, os.access(path, os.X_OK))
print(os.path.join(get_package_share_directory('pulltoy_ros'), 'config', 'pulltoy.yaml'))
"""


@pytest.mark.skipif(shutil.which('colcon', path=str(Path(sys.executable).parent)) is None,
                    reason='colcon-common-extensions is not installed')
def test_colcon_build_installs_the_three_executables_where_ros2_run_looks(tmp_path):
    source = tmp_path / 'src' / 'pulltoy_ros'
    source.mkdir(parents=True)
    for name in PACKAGE_FILES:
        if (REPO / name).is_dir():
            shutil.copytree(REPO / name, source / name,
                            ignore=shutil.ignore_patterns('__pycache__'))
        else:
            shutil.copy2(REPO / name, source / name)
    colcon = Path(sys.executable).parent / 'colcon'
    build = subprocess.run([str(colcon), 'build', '--base-paths', 'src'], cwd=tmp_path,
                           capture_output=True, text=True, timeout=120)
    assert build.returncode == 0, build.stdout + build.stderr
    lookup = subprocess.run(
        ['sh', '-c', f'. install/local_setup.sh && "{sys.executable}" -c "$0" "$@"', LOOKUP,
         *EXECUTABLES], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert lookup.returncode == 0, lookup.stderr
    lines = lookup.stdout.split('\n')
    prefix = tmp_path / 'install' / 'pulltoy_ros'
    for exe, line in zip(EXECUTABLES, lines):
        assert line == f'{prefix}/lib/pulltoy_ros/{exe} True', line
    assert Path(lines[len(EXECUTABLES)]).is_file()
