"""Tests for the package scaffold: package.xml, setup.py and a colcon build."""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from test.conftest import installed_env

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = 'crane_wind_sim'


def setup_metadata(*fields: str) -> list[str]:
    """Ask setup.py for metadata fields, e.g. ``setup_metadata('name', 'version')``."""
    result = subprocess.run(
        [sys.executable, 'setup.py', *(f'--{x}' for x in fields)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    return result.stdout.splitlines()[-len(fields) :]


@pytest.fixture
def install(colcon_install: Path) -> Path:
    """The package built by colcon (once per session); its install base."""
    return colcon_install


def test_package_xml_matches_setup_py() -> None:
    """package.xml is format 3, ament_python, and agrees with setup.py on name and version."""
    root = ET.parse(ROOT / 'package.xml').getroot()
    name, version, license_ = setup_metadata('name', 'version', 'license')

    assert root.tag == 'package'
    assert root.get('format') == '3'
    assert root.findtext('name') == name == PACKAGE
    assert root.findtext('version') == version
    assert root.findtext('license') == license_ == 'Apache-2.0'
    assert root.findtext('export/build_type') == 'ament_python'
    depends = {x.text for x in root.iter('exec_depend')}
    assert {'rclpy', 'std_msgs', 'sensor_msgs', 'python3-numpy', 'python3-scipy'} <= depends


def test_colcon_installs_executables(install: Path) -> None:
    """Colcon puts both console scripts where ros2 run looks for them."""
    for name in ('crane_sim', 'crane-wind-sim', 'wind_publisher'):
        script = install / 'lib' / PACKAGE / name
        assert script.is_file(), f'{script} missing'
        assert os.access(script, os.X_OK)


def test_colcon_installs_share_files(install: Path) -> None:
    """Colcon installs the ament index marker, package.xml and the msg_config files."""
    share = install / 'share' / PACKAGE
    index = install / 'share' / 'ament_index' / 'resource_index' / 'packages' / PACKAGE

    assert index.is_file()
    assert (share / 'package.xml').read_text() == (ROOT / 'package.xml').read_text()
    configs = sorted(x.name for x in (ROOT / 'msg_config').glob('*.yaml'))
    assert configs, 'msg_config/ has no *.yaml files'
    assert sorted(x.name for x in (share / 'msg_config').glob('*.yaml')) == configs
    bags = sorted(x.relative_to(ROOT) for x in (ROOT / 'bags').rglob('*') if x.is_file())
    assert all((share / x).is_file() for x in bags), 'bags/ not installed'


def test_colcon_install_is_importable(install: Path) -> None:
    """The installed package, not the source tree, is imported from the install's site-packages."""
    result = subprocess.run(
        [sys.executable, '-c', f'import {PACKAGE}.bag; print({PACKAGE}.__file__)'],
        cwd=install,
        env=installed_env(install),
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert Path(result.stdout.strip()).is_relative_to(install)


def test_installed_cli_help(install: Path) -> None:
    """The installed crane-wind-sim runs and lists the simulate subcommand."""
    result = subprocess.run(
        [str(install / 'lib' / PACKAGE / 'crane-wind-sim'), '--help'],
        cwd=install,
        env=installed_env(install),
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert 'simulate' in result.stdout


def test_the_colcon_build_compiles_the_core_into_the_install(install: Path) -> None:
    """setup.py's build ran crane_wind_sim.precompile on the built modules: the install holds numba's
    cache, and the installed package loads every compiled path from it (no cache file is written)."""
    (site,) = install.glob('lib/python3*/site-packages')
    cache = {p: p.stat().st_mtime_ns for p in site.rglob('__pycache__/*.nb[ic]')}
    assert any(p.name.startswith('kernel.run') for p in cache), sorted(p.name for p in cache)[:20]
    result = subprocess.run([sys.executable, '-m', f'{PACKAGE}.precompile'], cwd=install, env=installed_env(install),
                            capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    assert {p: p.stat().st_mtime_ns for p in site.rglob('__pycache__/*.nb[ic]')} == cache
