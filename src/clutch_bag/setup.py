from glob import glob

from setuptools import find_packages, setup

package_name = 'clutch_bag'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['data/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='clutch-hil developers',
    maintainer_email='dev@clutch-hil.invalid',
    description='MCAP (rosbag2 Jazzy layout) recorder, player, re-simulation and the inspect CLI for clutch-hil logs.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'recorder = clutch_bag.executables:recorder',
            'player = clutch_bag.executables:player',
            'foxglove_bridge = clutch_bag.executables:foxglove_bridge',
            'inspect = clutch_bag.inspect_cli:main',
        ],
    },
)
