# Copyright 2026 ParaSync developers
# SPDX-License-Identifier: Apache-2.0
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

import atexit
import shutil
import tempfile

from setuptools import find_packages, setup

# Build products go to a scratch directory removed on exit, never into the source tree (a pip install of the
# package leaves no build/ or .egg-info behind); colcon's own --build-base and --egg-base take precedence.
scratch = tempfile.mkdtemp(prefix='parasync-build-')
atexit.register(shutil.rmtree, scratch, True)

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
    extras_require={'test': ['pytest']},   # colcon test runs the package's test/ with pytest
    options={'build': {'build_base': scratch}, 'egg_info': {'egg_base': scratch}},
    zip_safe=True,
    maintainer='ParaSync developers',
    maintainer_email='parasync@users.noreply.github.com',
    description=('ParaSync controller node: SC-DC, APD-DC and the other synchronization laws over the plant '
                 'encoder readings.'),
    license='Apache-2.0',
    entry_points={'console_scripts': ['controller_node = parasync_control.controller_node:main']},
)
