from setuptools import find_packages, setup

package_name = 'parasync_record'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    # mcap has no rosdep key: it comes from pip (requirements.txt).
    install_requires=['setuptools', 'pyyaml', 'mcap'],
    zip_safe=True,
    maintainer='ParaSync engineers',
    maintainer_email='parasync@example.com',
    description='ParaSync MCAP recorder node and ROS-free bag I/O',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder_node = parasync_record.recorder_node:main',
            'parasync-analyze = parasync_record.analyze:main',
            'parasync-sim = parasync_record.sim_cli:main',
            'parasync-run = parasync_record.supervisor:main',
        ],
    },
)
