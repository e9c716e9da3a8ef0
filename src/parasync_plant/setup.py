from glob import glob

from setuptools import find_packages, setup

package_name = 'parasync_plant'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        *[('share/' + package_name + '/' + d.rstrip('/'), glob(d + '*.yaml') + glob(d + '*.xml'))
          for d in ['config/'] + sorted(glob('config/*/'))],
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ParaSync engineers',
    maintainer_email='parasync@example.com',
    description='ParaSync plant node: the stand-in for the cabinet and the robot it drives (encoders on /joint_states, /clock).',
    license='Apache-2.0',
    entry_points={'console_scripts': ['plant_node = parasync_plant.plant_node:main',
                                    'cabinet_node = parasync_plant.cabinet_node:main']},
)
