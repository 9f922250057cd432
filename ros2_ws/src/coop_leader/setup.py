from setuptools import find_packages, setup

package_name = 'coop_leader'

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
    description='Leader node (task to footsteps, IS-MPC, WBC) and keyboard teleoperation.',
    license='BSD-3-Clause',
    entry_points={
        'console_scripts': [
            'leader_node = coop_leader.leader_node:main',
            'teleop_node = coop_leader.teleop_node:main',
        ],
    },
)
