from setuptools import find_packages, setup

package_name = 'parasync_traj'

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
    maintainer='ParaSync engineers',
    maintainer_email='parasync@example.com',
    description='ParaSync trajectory node: streams the circle + sine references ahead of time in JointTrajectory chunks.',
    license='Apache-2.0',
    entry_points={'console_scripts': ['trajectory_node = parasync_traj.trajectory_node:main']},
)
