from glob import glob

from setuptools import find_packages, setup

package_name = 'clutch_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['data/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/sweeps', glob('config/sweeps/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='clutch-hil developers',
    maintainer_email='dev@clutch-hil.invalid',
    description='Launch files, scenario configurations, the offline coupled simulation and the suite runner of clutch-hil.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'run_suite = clutch_bringup.executables:run_suite',
            'composed_suite = clutch_bringup.executables:composed_suite',
            'resimulate = clutch_bringup.resimulate:main',
            'paper_scenarios = clutch_bringup.paper_scenarios:main',
            'sweep = clutch_bringup.sweep.cli:main',
        ],
    },
)
