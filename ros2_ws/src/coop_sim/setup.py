from setuptools import find_packages, setup

package_name = 'coop_sim'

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
    description='MuJoCo world, scenario files, simulator node, metrics, MCAP record and replay.',
    license='BSD-3-Clause',
    entry_points={
        'console_scripts': [
            'sim_node = coop_sim.sim_node:main',
            'record_node = coop_sim.record_node:main',
            'replay_node = coop_sim.replay_node:main',
        ],
    },
)
