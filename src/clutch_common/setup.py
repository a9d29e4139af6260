from setuptools import find_packages, setup

package_name = 'clutch_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='clutch-hil developers',
    maintainer_email='dev@clutch-hil.invalid',
    description='The wire contract of the clutch-hil suite: QoS, stamps, CDR codecs, parameter tables, '
                'the main() of every node, real-time scheduling.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
)
