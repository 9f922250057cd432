from setuptools import find_packages, setup

package_name = 'coop_ros'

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
    maintainer='coop-transport developers',
    maintainer_email='dev@coop-transport.org',
    description='The ROS edge shared by every node: message conversion, QoS, the agent node skeleton.',
    license='BSD-3-Clause',
    entry_points={
        'console_scripts': [
        ],
    },
)
