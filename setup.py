"""Install crane_wind_sim as a ROS 2 ament_python package."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from setuptools import find_packages, setup
from setuptools.command.build_py import build_py

PACKAGE = 'crane_wind_sim'

data_files = [
    ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
    (f'share/{PACKAGE}', ['package.xml']),
    (f'share/{PACKAGE}/msg_config', sorted(str(x) for x in Path('msg_config').glob('*.yaml'))),
    (f'share/{PACKAGE}/foxglove', sorted(str(x) for x in Path('foxglove').glob('*.json'))),
    (f'share/{PACKAGE}/rviz', sorted(str(x) for x in Path('rviz').glob('*.rviz'))),
    (f'share/{PACKAGE}/launch', sorted(str(x) for x in Path('launch').glob('*.launch.py'))),
]
# Bags are directories (metadata.yaml plus storage file): install each file under its folder,
# skipping hidden entries such as a BagWriter's leftover .<name>.partial-* directory.
bag_files: dict[str, list[str]] = {}
for path in sorted(Path('bags').rglob('*')):
    if path.is_file() and not any(part.startswith('.') for part in path.parts):
        bag_files.setdefault(f'share/{PACKAGE}/{path.parent.as_posix()}', []).append(str(path))
data_files += sorted(bag_files.items())



class BuildAndCompile(build_py):
    """build_py, then compile the core in the built modules (crane_wind_sim.precompile).

    numba keeps the machine code beside the modules, keyed on each file's modification time and
    size, which the build and the install keep: a colcon-built node starts from the cache instead
    of compiling for half a minute. Only when the build is installed from here (``setup.py ...
    install``, as colcon runs it): an editable install compiles in the source tree at first use
    (dev/bootstrap runs the precompile there), and a wheel does not keep the times. A failure is
    reported and the build goes on: the node then compiles at its first start, and says so.
    """

    def run(self) -> None:
        super().run()
        if self.editable_mode or 'install' not in self.distribution.commands:
            return
        path = os.pathsep.join(filter(None, [self.build_lib, os.environ.get('PYTHONPATH')]))
        env = {**os.environ, 'PYTHONPATH': path}
        print(f'compiling the core in {self.build_lib} (python -m {PACKAGE}.precompile)', flush=True)
        result = subprocess.run([sys.executable, '-m', f'{PACKAGE}.precompile'], cwd=self.build_lib, env=env,
                                stdin=subprocess.DEVNULL, check=False)
        if result.returncode != 0:
            print(f'warning: the core was not compiled (exit {result.returncode}); crane_sim compiles it at its '
                  'first start', file=sys.stderr)


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=data_files,
    install_requires=['setuptools'],
    zip_safe=True,
    cmdclass={'build_py': BuildAndCompile},
    maintainer='crane_wind_sim maintainers',
    maintainer_email='crane_wind_sim@example.com',
    description="Simulates a rotary crane's suspended load swinging under wind.",
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'crane_sim = crane_wind_sim.ros.executable:run_simulator',
            'crane-wind-sim = crane_wind_sim.app.cli:main',
            'wind_publisher = crane_wind_sim.ros.wind_publisher:main',
            'cycle_publisher = crane_wind_sim.ros.cycle_publisher:main',
            'anti_sway = crane_wind_sim.ros.anti_sway:main',
        ],
        # The test kit for users' controller tests: fixtures crane_sim, crane_sim_factory, ...
        'pytest11': ['crane_wind_sim = crane_wind_sim.testing'],
    },
)
