from setuptools import find_packages, setup

package_name = 'parasync_control'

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
    description='ParaSync controller node: SC-DC, APD-DC and the other synchronization laws over the plant encoder readings.',
    license='Apache-2.0',
    entry_points={'console_scripts': ['controller_node = parasync_control.controller_node:main']},
)
