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

"""SC–DC on the Par4 (PD's stiffness and damping plus 000's coupling, config/par4_sim.yaml) is unstable in the linear
sense on the plausible drive train: the sampled loop has ρ > 1, a growing ≈ 12 Hz mode on joint 4 (Table 2's
softest damping, K_D1 = 0.25 V·s/rad), and the run without its Coulomb term trips the cabinet; with it (the
platform's default) the smooth sign's slope holds the mode, as it held SPD–TDE as printed (test_tde_stability)."""
import numpy as np
import pytest

from parasync_core import loop
from parasync_core.setups import load_run
from parasync_core.sim import runner

from conftest import CONFIG
from test_engines import overlay


def sc_dc(name: str) -> list[str]:
    return [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'par4' / f'{name}.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml')]


def growing_mode(lp: loop.Loop) -> tuple[float, np.ndarray]:
    """|z| of the closed loop's largest mode and its joint amplitudes |q| (normalized to the largest)."""
    z, v = np.linalg.eig(lp.closed_loop)
    k = int(np.argmax(np.abs(z)))
    q = np.abs(lp.plant.C @ v[:lp.plant.A.shape[0], k])
    return float(abs(z[k])), q / q.max()


@pytest.mark.parametrize('name', ['case1', 'case2'])
def test_the_linear_loop_is_unstable_on_joint_4(name):
    lp = loop.linearize(load_run(sc_dc(name)))
    rho, q = growing_mode(lp)
    assert lp.spectral_radius > 1.005 and rho == pytest.approx(lp.spectral_radius)
    assert int(np.argmax(q)) == 3 and np.sort(q)[-2] < 0.5, q
    zeta, hz = lp.least_damped()
    assert zeta < 0 and 5.0 < hz < 15.0, (zeta, hz)


def test_the_coupling_takes_the_damping_pd_had():
    """PD's gains alone (SC–DC's Λv, Λv D) are stable; SC–DC's least-damped mode is the one that grows."""
    pd = loop.linearize(load_run(sc_dc('case1')[:2] + [str(CONFIG / 'laws' / 'pd.yaml')]))
    assert pd.spectral_radius < 0.99 and pd.least_damped()[0] > 0.05


def test_only_coulomb_holds_it(tmp_path):
    """6 s of case 1: without the Coulomb term the cabinet's fatal following error trips; with it, no trip and the
    last 2 s stay below 0.1°."""
    def run(coulomb: bool):
        plant = {} if coulomb else {'coulomb': [0.0] * 4}
        extra = overlay(tmp_path, f'c{coulomb}', {'/**': {'duration': 6.0}, 'plant': plant})
        return runner.run(load_run(sc_dc('case1') + [extra]), 'numba')
    assert run(False).meta['cabinet']['trip'] == 'fatal_following_error'
    held = run(True)
    assert held.meta['cabinet']['trip'] is None
    assert np.degrees(np.abs(held.q_ref - held.q_meas))[800:].max() < 0.1
