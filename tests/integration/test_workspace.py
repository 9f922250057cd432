"""The workspace as a user gets it: installed executables, and coop_control free of ROS."""

from __future__ import annotations

import pathlib
import subprocess
import sys

import pytest
from conftest import REPO_ROOT

INSTALL = REPO_ROOT / 'ros2_ws' / 'install'
EXECUTABLES = [
    ('coop_sim', 'sim_node'),
    ('coop_sim', 'record_node'),
    ('coop_sim', 'replay_node'),
    ('coop_leader', 'leader_node'),
    ('coop_leader', 'teleop_node'),
    ('coop_follower', 'follower_node'),
]


@pytest.mark.parametrize(('package', 'executable'), EXECUTABLES)
def test_executable_installed_and_help_exits_zero(package, executable):
    path = INSTALL / package / 'lib' / package / executable
    assert path.is_file(), f'{path} missing: run scripts/setup.sh'
    result = subprocess.run([str(path), '--help'], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert f'usage: {executable}' in result.stdout


def test_coop_control_imports_without_rclpy():
    """Every coop_control module imports in a fresh interpreter without pulling in rclpy."""
    script = (
        'import importlib, pkgutil, sys\n'
        'import coop_control\n'
        'names = [m.name for m in pkgutil.walk_packages(coop_control.__path__, "coop_control.")]\n'
        'for n in names: importlib.import_module(n)\n'
        'bad = sorted(m for m in sys.modules if m.split(".")[0] in ("rclpy", "rosidl_runtime_py", "coop_ros"))\n'
        'assert not bad, bad\n'
        'print(len(names))\n'
    )
    result = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert int(result.stdout.strip()) >= 2


def test_coop_control_source_never_imports_ros():
    """A static check too, so an import hidden in a function body is caught."""
    src = pathlib.Path(REPO_ROOT / 'ros2_ws' / 'src' / 'coop_control' / 'coop_control')
    forbidden = ('import rclpy', 'from rclpy', 'import coop_ros', 'from coop_ros', 'from coop_msgs')
    offenders = [
        str(p.relative_to(REPO_ROOT))
        for p in src.rglob('*.py')
        if any(
            line.strip().startswith(forbidden) for line in p.read_text().splitlines()
        )
    ]
    assert not offenders, offenders
