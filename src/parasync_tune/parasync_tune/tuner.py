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

"""Robust gain tuning: Optuna proposes gains, every candidate is judged on the whole set of perturbed plants.

A candidate's numbers (:func:`judge`), from one row per plant (:mod:`.evaluate`, the linearized loop included):

- objective  J = statistic over plants of Σ_g w_g · mean over joints of metric g (SI: m or rad);
- ripple     R = statistic over plants of the worst joint's ``ripple.rms`` (effort units);
- constraints, each ≤ 0 when met (Optuna's convention): R − R_max; worst peak and RMS effort − their limits;
  plants whose cabinet stopped or whose run diverged; margin limits − the worst loop-at-a-time gain and phase
  margins; the worst closed-loop spectral radius − 1.

The study is multi-objective over (J, R) with those constraints (TPE, seeded), asked ``batch`` candidates at a
time, told in the order asked, so the trials do not depend on how many workers evaluate them. The first
candidate is the base files' own gains: the starting point every result is compared with. Without ``settings``
it is the optimizer's first trial (every factor 1); with them, whose base value may lie outside their range
(no output filter), it is judged alone first and not told, and the optimizer's trials follow as 1, 2, …, the
first of them the base gains with each setting at the point of its range nearest its base value
(:meth:`~parasync_tune.tune_spec.Tuning.nearest_settings`; no filter: the highest cutoff). A candidate whose
configuration a node would refuse (e.g. M̄ past 001 eq. 25) is not run: it is infeasible (constraint
``configuration``) and its reason is kept in the trials table.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from parasync_core import metrics
from parasync_core.params.reader import ConfigError
from parasync_core.setups import RunConfig

from . import sweep
from .spec import Sweep
from .tune_spec import Tuning

BIG = 1e300          # what a constraint reads when its value is not finite (Optuna needs numbers)


@dataclass
class Judged:
    """One candidate judged on the plant set."""

    number: int
    factors: dict
    gains: dict
    objective: float
    ripple: float
    peak: float
    rms: float
    trips: int
    gain_db: float
    phase_deg: float
    radius: float
    settings: dict = field(default_factory=dict)       # the tuned settings (controller key → value; none: base)
    violations: dict = field(default_factory=dict)     # constraint → value, met when ≤ 0
    rows: list = field(default_factory=list)
    refused: str = ''                                  # why its configuration was refused (then never run)

    @property
    def feasible(self) -> bool:
        return all(v <= 0.0 for v in self.violations.values()) and math.isfinite(self.objective)

    def plant_means(self) -> dict[str, float]:
        return plant_means_of(self.rows)

    def record(self) -> dict[str, Any]:
        """The trial's row of the trials table."""
        out: dict[str, Any] = {'trial': self.number, 'objective': self.objective, 'ripple': self.ripple,
                               'effort_peak': self.peak, 'effort_rms': self.rms, 'trips': self.trips,
                               'gain_margin_db': self.gain_db, 'phase_margin_deg': self.phase_deg,
                               'spectral_radius': self.radius, 'feasible': self.feasible, 'refused': self.refused}
        out.update(self.plant_means())
        out.update({f'violation.{k}': v for k, v in self.violations.items()})
        out.update({f'factor.{k}': v for k, v in self.factors.items()})
        out.update({f'gain.{g}.{i}': x for g, v in self.gains.items() for i, x in enumerate(v, start=1)})
        out.update({f'setting.{k}': v for k, v in self.settings.items()})
        return out


MEANS = tuple(f'{group}.{stat}.' for group in metrics.GROUPS for stat in metrics.STATISTICS) \
    + ('ripple.rms.', 'effort.rms.')     # every error statistic an objective can weigh (000: MAE, 001: RMSE)


def plant_means_of(rows: list[dict]) -> dict[str, float]:
    """Per joint (axis), the mean over the plants of the error, ripple and effort columns (``mean.<column>``)."""
    cols = [k for k in (rows[0] if rows else {}) if k.startswith(MEANS)]
    return {f'mean.{k}': float(np.mean([r[k] for r in rows])) for k in cols}


def plant_objective(tuning: Tuning, row: dict) -> float:
    """Σ_g w_g · mean over joints of ``row``'s metric g."""
    total = 0.0
    for group, w in tuning.objective.weights.items():
        cols = [v for k, v in row.items() if k.startswith(group + '.')]
        total += w * (float(np.mean(cols)) if cols else math.nan)
    return total


def statistic(tuning: Tuning, values: Sequence[float]) -> float:
    v = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(v)):
        return math.inf
    return float(np.mean(v)) if tuning.objective.statistic == 'mean' else \
        float(np.quantile(v, tuning.objective.quantile))


def ripple_of(tuning: Tuning, rows: list[dict]) -> float:
    """R: the statistic over the plants of the worst joint's ripple."""
    return statistic(tuning, [_worst([r], 'ripple.rms') for r in rows])


def _worst(rows: list[dict], prefix: str, pick=max) -> float:
    vals = [v for r in rows for k, v in r.items() if k.startswith(prefix + '.')]
    return float(pick(vals)) if vals else math.nan


def judge(tuning: Tuning, number: int, factors: dict, gains: dict, rows: list[dict],
          ripple_limit: float | None) -> Judged:
    """A candidate's objective, ripple and constraint values from its rows (module doc)."""
    c = tuning.constraints
    ripple = ripple_of(tuning, rows)
    j = Judged(number, dict(factors), gains, statistic(tuning, [plant_objective(tuning, r) for r in rows]), ripple,
               _worst(rows, 'effort.peak'), _worst(rows, 'effort.rms'),
               sum(1 for r in rows if r['stopped'] or r['diverged']), _worst(rows, 'loop.gain_db', min),
               _worst(rows, 'loop.phase_deg', min), max(r['loop.spectral_radius'] for r in rows), rows=rows)
    v = {}
    if ripple_limit is not None:
        v['ripple_rms'] = j.ripple - ripple_limit
    v['effort_peak'], v['effort_rms'] = j.peak - c['effort_peak'], j.rms - c['effort_rms']
    if c['no_trip']:
        v['no_trip'] = float(j.trips)
    v['gain_margin_db'] = c['gain_margin_db'] - j.gain_db
    v['phase_margin_deg'] = c['phase_margin_deg'] - j.phase_deg
    v['spectral_radius'] = j.radius - 1.0
    v['configuration'] = 0.0                           # run, so a node accepted it (:func:`refused`)
    j.violations = {k: (BIG if math.isnan(x) else min(max(x, -BIG), BIG)) for k, x in v.items()}
    return j


def validated(candidate: Sweep) -> tuple[list[RunConfig], str]:
    """A candidate's run configurations, one per plant, and '' — or none and why one is refused: the checks a node
    makes when it is built (e.g. 001 eq. 25 on M̄) that a search may cross (:func:`parasync_tune.sweep.config`).
    The configurations are those its evaluation runs here: each plant is loaded once."""
    pts = candidate.points()
    try:
        return [sweep.config(candidate, i, pts) for i in range(len(pts))], ''
    except ConfigError as exc:
        return [], str(exc)


def refused(number: int, factors: dict, gains: dict, why: str) -> Judged:
    """A candidate never run because its configuration was refused: infeasible (constraint ``configuration``)."""
    nan = math.nan
    return Judged(number, dict(factors), gains, math.inf, math.inf, nan, nan, 0, nan, nan, nan,
                  violations={'configuration': BIG}, refused=why)


class Evaluator:
    """Runs candidates' plant sets: on a Dask client (each candidate's plants cut into batches) or here."""

    def __init__(self, client=None) -> None:
        self.client = client

    def rows(self, sweeps: list[Sweep], cfgs: list[list[RunConfig]] | None = None) -> list[list[dict]]:
        """Each candidate's rows, one per plant; ``cfgs``: their configurations (:func:`validated`), run as they are
        here (a Dask worker loads its own: a configuration does not pickle)."""
        pts = [s.points() for s in sweeps]
        if self.client is None:
            return [sweep.evaluate(s, range(len(p)), p, c) for s, p, c in zip(sweeps, pts, cfgs or [None] * len(pts))]
        from .cluster import worker_count
        w = worker_count(self.client)
        futures = [[self.client.submit(sweep.evaluate, s, b, p, pure=False)
                    for b in sweep.batches(range(len(p)), max(1, w // max(1, len(sweeps))))]
                   for s, p in zip(sweeps, pts)]
        return [[r for f in fs for r in f.result()] for fs in futures]


@dataclass
class Study:
    """The outcome of a tuning: every judged candidate, the base gains' numbers, the limit R_max used."""

    tuning: Tuning
    trials: list[Judged]
    ripple_limit: float | None

    @property
    def base(self) -> Judged:
        return self.trials[0]

    @property
    def best(self) -> Judged | None:
        """The feasible candidate with the lowest objective (None if none is feasible)."""
        ok = [t for t in self.trials if t.feasible]
        return min(ok, key=lambda t: (t.objective, t.number)) if ok else None

    def best_within(self, ripple: float) -> Judged | None:
        ok = [t for t in self.trials if t.feasible and t.ripple <= ripple]
        return min(ok, key=lambda t: (t.objective, t.number)) if ok else None

    def front(self) -> list[Judged]:
        """The feasible candidates no other feasible one beats on both objective and ripple, by ripple."""
        ok = sorted((t for t in self.trials if t.feasible), key=lambda t: (t.ripple, t.objective, t.number))
        out, best = [], math.inf
        for t in ok:
            if t.objective < best:
                out.append(t)
                best = t.objective
        return out


def tune(tuning: Tuning, evaluator: Evaluator, progress: Callable[[str], None] | None = None) -> Study:
    """Run the study (module doc)."""
    import optuna
    from optuna.distributions import FloatDistribution
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    say = progress or (lambda s: print(s, file=sys.stderr, flush=True))
    dims = {name: FloatDistribution(lo, hi, log=True) for name, _, _, lo, hi in tuning.dimensions()}
    sampler = optuna.samplers.TPESampler(seed=tuning.seed, multivariate=True,
                                         n_startup_trials=max(1, min(10, tuning.trials // 4)))
    study = optuna.create_study(directions=['minimize', 'minimize'], sampler=sampler)
    judged: list[Judged] = []
    limit, offset = None, 0
    if tuning.settings:                                # the base may lie outside the space: judged alone (doc)
        ones = {name: 1.0 for name, gain, _, _, _ in tuning.dimensions() if gain}
        judged, limit = _judge(tuning, evaluator, [(0, ones, tuning.base_gains, {})], None)
        offset = 1
    study.enqueue_trial({name: 1.0 for name in dims} | tuning.nearest_settings())
    while len(judged) < tuning.trials:
        asked = [study.ask(dims) for _ in range(min(tuning.batch, tuning.trials - len(judged)))]
        items = [(t.number + offset, {k: v for k, v in t.params.items() if k not in tuning.settings},
                  tuning.gains(t.params), tuning.setting_values(t.params)) for t in asked]
        batch, limit = _judge(tuning, evaluator, items, limit)
        judged += batch
        for t, j in zip(asked, batch):
            for name, value in j.violations.items():
                t.set_constraint(name, value)
            if math.isfinite(j.objective) and math.isfinite(j.ripple):
                study.tell(t, [j.objective, j.ripple])
            else:
                study.tell(t, state=optuna.trial.TrialState.FAIL)
        best = Study(tuning, judged, limit).best
        say(f'[tune] {len(judged)}/{tuning.trials} candidates; best feasible objective '
            f'{best.objective:.4g} (trial {best.number})' if best else
            f'[tune] {len(judged)}/{tuning.trials} candidates; none feasible yet')
    return Study(tuning, judged, limit)


def _judge(tuning: Tuning, evaluator: Evaluator, items: list[tuple[int, dict, dict, dict]],
           limit: float | None) -> tuple[list[Judged], float | None]:
    """Judge candidates (number, factors, gains, settings) on the plant set; R_max from the first one's rows if
    not known yet (the base: checked before any run)."""
    cands = [tuning.candidate(g, st) for _, _, g, st in items]
    cfgs, why = zip(*map(validated, cands))
    ok = [i for i, w in enumerate(why) if not w]
    done = iter(evaluator.rows([cands[i] for i in ok], [cfgs[i] for i in ok]))
    rows = [None if w else next(done) for w in why]
    if limit is None:
        limit = ripple_limit(tuning, rows[0])
    out = [refused(n, f, g, w) if w else judge(tuning, n, f, g, r, limit)
           for (n, f, g, _), r, w in zip(items, rows, why)]
    for j, (_, _, _, st) in zip(out, items):
        j.settings = dict(st)
    return out, limit


def ripple_limit(tuning: Tuning, base_rows: list[dict]) -> float | None:
    """R_max: the constraint as given, or that factor times the base gains' own ripple."""
    c = tuning.constraints['ripple_rms']
    if isinstance(c, dict):
        return c['relative'] * ripple_of(tuning, base_rows)
    return c
