from glob import glob

from setuptools import find_packages, setup

package_name = 'clutch_dynamics'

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
    description='Torsional 9/8-DOF powertrain model of Gkinis et al. (2019) with stick-slip dry-clutch friction, and the dynamics node.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'dynamics_node = clutch_dynamics.executables:dynamics_node',
            'modes = clutch_dynamics.modes_cli:run',
        ],
    },
)
