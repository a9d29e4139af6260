from glob import glob

from setuptools import find_packages, setup

package_name = 'clutch_thermal'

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
    description='Lumped thermal network of the dry clutch (friction disc, flywheel, pressure plate) of Gkinis et al. (2019), and the thermal node.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'thermal_node = clutch_thermal.executables:thermal_node',
        ],
    },
)
