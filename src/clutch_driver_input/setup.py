from glob import glob

from setuptools import find_packages, setup

package_name = 'clutch_driver_input'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['data/*.csv', 'data/*.yaml', 'data/pedal_curves/*.csv']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='clutch-hil developers',
    maintainer_email='dev@clutch-hil.invalid',
    description='Pedal and clamp-load profiles of dry-clutch engagements and the profile player node.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'profile_player = clutch_driver_input.executables:profile_player',
        ],
    },
)
