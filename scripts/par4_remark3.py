"""Remark 3 of 001 for the empty SPD row of Table 2: β₂ "selected according to trial and error, starting from 0,
with a step size of 0.1", with K_P2 = K_P1 and K_D2 = K_D1 (the remark builds SPD on the PD gains).

    .venv/bin/python scripts/par4_remark3.py [--case config/par4/case1.yaml] [--duration 40] [--max 1.0]

Runs SPD in-process for β₂ = 0, 0.1, … (all four joints alike; β₂ = 0 is PD) on the given case and prints the
mean tracking and synchronization RMSE [deg]. The remark gives no stopping rule (on the real robot: where
vibration sets in); in simulation both RMSE keep falling with β₂, so the rule here is the paper's own result:
stop at the first step whose synchronization RMSE is lower than PD's by at least SPD's mean reduction in
Table 4 (14.9 %). The result is ``gains.spd.beta`` of config/par4_sim.yaml (README "The 4-DOF robot").
"""
from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

import numpy as np

from parasync_core import metrics
from parasync_core.setups import load_run
from parasync_core.sim import runner

ROOT = Path(__file__).resolve().parents[1]
#: 001 Table 4 (case 1), synchronization RMSE [deg] of PD and SPD: SPD's mean reduction is the stopping rule
TABLE4_PD = np.array([0.1781, 0.1834, 0.1233, 0.1437])
TABLE4_SPD = np.array([0.1328, 0.1530, 0.1100, 0.1342])
TARGET = float(np.mean(1.0 - TABLE4_SPD / TABLE4_PD))


def rmse_deg(paths: list[str], beta: float, duration: float) -> tuple[float, float]:
    """Mean tracking and synchronization RMSE [deg] of SPD with β₂ = ``beta`` (compiled engine)."""
    with tempfile.TemporaryDirectory() as tmp:
        overlay = Path(tmp) / 'duration.yaml'
        overlay.write_text(f'/**: {{ros__parameters: {{duration: {duration!r}}}}}\n')
        cfg = load_run([*paths, str(overlay)])
    values = dict(cfg.controller.values, beta=(beta,) * len(cfg.controller.values['beta']))
    ts = runner.run(dataclasses.replace(cfg, controller=cfg.controller.with_gains(values)), 'numba')
    s = metrics.summary(metrics.error_series(ts.t, ts.q_ref, ts.q_meas))
    return tuple(float(np.degrees(np.mean(s[g]['rmse']))) for g in ('tracking', 'synchronization'))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--case', default=str(ROOT / 'config/par4/case1.yaml'))
    ap.add_argument('--duration', type=float, default=40.0)
    ap.add_argument('--max', type=float, default=1.0)
    a = ap.parse_args()
    paths = [str(ROOT / 'config/par4_sim.yaml'), a.case, str(ROOT / 'config/laws/spd.yaml')]
    pd_sync = None
    for beta in np.round(np.arange(0.0, a.max + 1e-9, 0.1), 1):
        track, sync = rmse_deg(paths, float(beta), a.duration)
        pd_sync = sync if pd_sync is None else pd_sync
        reduction = 1.0 - sync / pd_sync
        print(f'beta {beta:.1f}: tracking {track:.4f} deg, synchronization {sync:.4f} deg '
              f'({100 * reduction:.1f} % below PD)', flush=True)
        if reduction >= TARGET:
            print(f'Remark 3 choice: beta = {beta:.1f} (first step with ≥ {100 * TARGET:.1f} % less '
                  'synchronization error than PD, as SPD in 001 Table 4)')
            return
    print(f'no beta up to {a.max} reaches {100 * TARGET:.1f} %')

if __name__ == '__main__':
    main()
