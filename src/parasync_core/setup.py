from setuptools import find_packages, setup

package_name = 'parasync_core'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools', 'numpy', 'pyyaml', 'numba'],
    zip_safe=True,
    maintainer='ParaSync engineers',
    maintainer_email='parasync@example.com',
    description='ROS-free numerical core of ParaSync',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'parasync-bench = parasync_core.bench:main',
        ],
    },
)
