"""Install crane_wind_sim as a ROS 2 ament_python package."""

from __future__ import annotations

from pathlib import Path

from setuptools import find_packages, setup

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

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=data_files,
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='crane_wind_sim maintainers',
    maintainer_email='crane_wind_sim@example.com',
    description="Simulates a rotary crane's suspended load swinging under wind.",
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'crane_sim = crane_wind_sim.ros.executable:run_simulator',
            'crane-wind-sim = crane_wind_sim.cli:main',
            'wind_publisher = crane_wind_sim.ros.wind_publisher:main',
            'cycle_publisher = crane_wind_sim.ros.cycle_publisher:main',
            'anti_sway = crane_wind_sim.ros.anti_sway:main',
        ],
        # The test kit for users' controller tests: fixtures crane_sim, crane_sim_factory, ...
        'pytest11': ['crane_wind_sim = crane_wind_sim.testing'],
    },
)
