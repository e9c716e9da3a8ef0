from setuptools import find_packages, setup

package_name = 'parasync_tune'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    # distributed, optuna and pyarrow have no rosdep keys: they come from pip (requirements.txt).
    install_requires=['setuptools', 'numpy', 'pyyaml', 'distributed', 'optuna', 'pyarrow', 'matplotlib',
                      'scipy'],
    zip_safe=True,
    maintainer='ParaSync engineers',
    maintainer_email='parasync@example.com',
    description='ParaSync sweeps and robust gain tuning on Dask distributed (ROS-free)',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'parasync-sweep = parasync_tune.sweep_cli:main',
            'parasync-tune = parasync_tune.tune_cli:main',
            'parasync-calibrate = parasync_tune.calibrate_cli:main',
        ],
    },
)
