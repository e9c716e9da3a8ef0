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

"""A gain tuning described in YAML, read and checked before any run starts.

::

    base: [../tapmp_sim.yaml, ../laws/sc_dc.yaml]   # the experiment (the law: the base files', or ``law``)
    law: sc_dc
    set: {shared.duration: 2.5}                    # fixed for every run (optional; not the tuned law's gains)
    gains:                                         # per law, the search space: factors on the base gains,
      sc_dc: {lambda_p: [0.25, 16.0], lambda_v: [0.25, 16.0]}   # log-uniform, one per joint
      apd_dc: {kp: [0.25, 16.0], kv: [0.25, 16.0]}              #   (``per_joint: false``: one per gain)
    per_joint: true
    settings:                                      # controller keys tuned with the gains, for every law:
      controller.output_filter.cutoff: [300.0, 4500.0]   # absolute [low, high], log-uniform, one for all joints
    plants:                                        # the Monte-Carlo set every candidate is judged on
      design: lhs                                  #   (a sweep design over plant keys, parasync_tune.spec)
      samples: 64
      seed: 11
      vary: {plant.body.m2: {range: [0.95, 1.05], scale: true}, plant.command_delay: {values: [1, 2]}}
    objective:
      weights: {tracking.mae: 1.0, synchronization.mae: 1.0}   # Σ_g w_g · mean over joints, SI (m or rad)
      statistic: mean                              # over the plants: mean | quantile
      quantile: 0.9
    constraints:                                   # every one on every plant
      ripple_rms: {relative: 1.0}                  # ≤ this × the base gains' ripple (or an absolute number)
      effort_peak: 60.0                            # ≤ [N or N·m] on every joint and plant
      effort_rms: .inf
      gain_margin_db: 6.0                          # loop-at-a-time, linearized sampled loop with its delay
      phase_margin_deg: 45.0
      no_trip: true                                # no cabinet stop, no divergence
    budget: {trials: 200, batch: 8, seed: 1}       # candidates, evaluated ``batch`` at a time; optimizer seed

The optimizer is Optuna's TPE, multi-objective over (objective, ripple) with the constraints, so one study gives
both the tuned point at the ripple budget and the Pareto front of error against ripple. A ``settings`` key is
searched in absolute values, not as a factor: its base value (e.g. no output filter, cutoff ``.inf``) need not
lie in the range, so the base candidate is judged on its own and not told to the optimizer
(:func:`parasync_tune.tuner.tune`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from parasync_core import metrics
from parasync_core.control.laws import LAWS
from parasync_core.params.reader import ConfigError, read_yaml

from . import spec
from .spec import Sweep
from .variation import parse_key

TOP_KEYS = ('base', 'law', 'set', 'gains', 'per_joint', 'settings', 'plants', 'objective', 'constraints', 'budget',
            'engine')
CONSTRAINTS = {'ripple_rms': None, 'effort_peak': math.inf, 'effort_rms': math.inf, 'gain_margin_db': 6.0,
               'phase_margin_deg': 45.0, 'no_trip': True}
STATISTICS = ('mean', 'quantile')


@dataclass(frozen=True)
class Objective:
    weights: dict            # metric group (tracking.mae, …) → weight
    statistic: str
    quantile: float


@dataclass(frozen=True)
class Tuning:
    """A checked tuning: the plant set as a sweep, the law, the gain space, objective, constraints, budget."""

    path: str
    doc: dict
    plants: Sweep            # base files + fixed keys + the perturbed plants
    law: str
    base_gains: dict         # gain → per-joint values of the base files
    space: dict              # gain → (low, high) factor
    per_joint: bool
    settings: dict           # controller key → (low, high), absolute, one value for every joint
    objective: Objective
    constraints: dict
    trials: int
    batch: int
    seed: int

    @property
    def digest(self) -> str:
        return self.plants.digest

    def dimensions(self) -> list[tuple[str, str, int | None, float, float]]:
        """The optimizer's parameters: (name, gain or None for a setting, joint or None, low, high)."""
        n = len(next(iter(self.base_gains.values())))
        settings = [(k, None, None, lo, hi) for k, (lo, hi) in self.settings.items()]
        if not self.per_joint:
            return [(g, g, None, lo, hi) for g, (lo, hi) in self.space.items()] + settings
        return [(f'{g}.{j}', g, j, lo, hi) for g, (lo, hi) in self.space.items() for j in range(1, n + 1)] + settings

    def gains(self, factors: dict[str, float]) -> dict[str, list[float]]:
        """The law's gains for the optimizer's factors (gains outside the space keep their base values)."""
        out = {g: list(v) for g, v in self.base_gains.items()}
        for name, g, j, _, _ in self.dimensions():
            for i in range(len(out[g]) if g else 0):
                if j is None or i == j - 1:
                    out[g][i] = self.base_gains[g][i] * factors[name]
        return out

    def nearest_settings(self) -> dict[str, float]:
        """Each setting at the point of its range nearest the base files' value (a per-joint value: its largest)."""
        out = {}
        for k, (lo, hi) in self.settings.items():
            v = self.plants.base.value(parse_key(k))
            out[k] = min(max(max(v) if isinstance(v, list) else v, lo), hi)
        return out

    def setting_values(self, params: dict[str, float]) -> dict[str, float]:
        """The settings among the optimizer's parameters (none: the base files' values stand)."""
        return {k: params[k] for k in self.settings if k in params}

    def candidate(self, gains: dict[str, list[float]], settings: dict[str, float] | None = None,
                  nominal: bool = False) -> Sweep:
        """The plant set (or only the nominal plant) run with ``gains`` and ``settings``."""
        fixed = {**self.plants.fixed, 'controller.law': self.law,
                 **{f'controller.gains.{self.law}.{g}': v for g, v in gains.items()}, **(settings or {})}
        sw = replace(self.plants, fixed=fixed, linear=True)
        return replace(sw, dims=[], design='grid') if nominal else sw


def load(path: str | Path, law: str | None = None) -> Tuning:
    """Read and check a tuning description (``law`` overrides its law; ConfigError: one line, file and key)."""
    path = str(path)
    doc = read_yaml(path)
    if not isinstance(doc, dict):
        raise ConfigError(f'{path}: expected a mapping with keys {", ".join(TOP_KEYS)}')
    for key in doc:
        _require(key in TOP_KEYS, f'{path}: {key}', f'one of {", ".join(TOP_KEYS)}', key)
    plants_doc = doc.get('plants') or {}
    _require(isinstance(plants_doc, dict), f'{path}: plants', 'a mapping (design, samples, seed, vary)', plants_doc)
    for key in plants_doc:
        _require(key in ('design', 'samples', 'seed', 'vary'), f'{path}: plants.{key}',
                 'one of design, samples, seed, vary', key)
    sweep_doc = {'base': doc.get('base'), 'set': doc.get('set') or {}, 'engine': doc.get('engine', 'numba'),
                 **plants_doc}
    plants = spec.from_doc(path, sweep_doc, 'plants.')
    law = law or doc.get('law') or plants.base.flats['controller'].values.get('law')
    _require(law in LAWS, f'{path}: law', f'one of {", ".join(LAWS)}', law)
    _not_the_search(path, plants, law)
    base_gains = _base_gains(plants, law, path)
    spaces = doc.get('gains')
    _require(isinstance(spaces, dict) and law in spaces, f'{path}: gains', f'a search space for {law}', spaces)
    space = _space(f'{path}: gains.{law}', spaces[law], base_gains)
    settings = _settings(f'{path}: settings', doc.get('settings') or {}, plants)
    per_joint = doc.get('per_joint', True)
    _require(isinstance(per_joint, bool), f'{path}: per_joint', 'true or false', per_joint)
    budget = doc.get('budget') or {}
    trials, batch, seed = budget.get('trials', 200), budget.get('batch', 8), budget.get('seed', 0)
    for k, v in (('trials', trials), ('batch', batch)):
        _require(isinstance(v, int) and v >= 1, f'{path}: budget.{k}', 'an integer ≥ 1', v)
    _require(isinstance(seed, int) and seed >= 0, f'{path}: budget.seed', 'an integer ≥ 0', seed)
    return Tuning(path, doc, plants, law, base_gains, space, per_joint, settings,
                  _objective(path, doc.get('objective') or {}),
                  _constraints(path, doc.get('constraints') or {}), trials, batch, seed)


def with_constraints(t: Tuning, items: list[str]) -> Tuning:
    """``t`` with constraints overridden by ``KEY=VALUE`` items (a command line's), checked like the file's."""
    given = dict(t.doc.get('constraints') or {})
    for item in items:
        key, sep, value = item.partition('=')
        _require(bool(sep), f'--constraint {item}', 'KEY=VALUE', item)
        given[key] = yaml.safe_load(value)
    return replace(t, constraints=_constraints('--constraint', given),
                   doc={**t.doc, 'constraints': given})


def _not_the_search(path: str, plants: Sweep, law: str) -> None:
    """Refuse ``set`` or ``plants.vary`` keys on the tuned law's gains: every candidate writes those (factors × the
    base files' values), so such a key would be silently overridden."""
    for where, keys in (('set', plants.fixed), ('plants.vary', [d.key.text for d in plants.dims])):
        for k in keys:
            key = parse_key(k)
            _require(not (key.node == 'controller' and key.name.startswith(f'gains.{law}.')), f'{path}: {where}.{k}',
                     f"no gain of the tuned law {law} (the candidates set them: give the starting gains in a "
                     "base file)", k)


def _base_gains(plants: Sweep, law: str, path: str) -> dict[str, list[float]]:
    out = {}
    for g in LAWS[law].gains:
        key = parse_key(f'controller.gains.{law}.{g.name}')
        try:
            out[g.name] = [float(v) for v in plants.base.value(key)]
        except ValueError as exc:
            raise ConfigError(f'{path}: base: {key.text}: {exc}') from None
    return out


def _space(where: str, gains: Any, base: dict) -> dict[str, tuple[float, float]]:
    _require(isinstance(gains, dict) and gains, where, 'a mapping of gain names to [low, high] factors', gains)
    out = {}
    for g, rng in gains.items():
        _require(g in base, f'{where}.{g}', f'a gain of the law ({", ".join(base)})', g)
        out[g] = _bounds(f'{where}.{g}', rng, '[low, high] factors')
    return out


def _settings(where: str, doc: Any, plants: Sweep) -> dict[str, tuple[float, float]]:
    _require(isinstance(doc, dict), where, 'a mapping of controller keys to [low, high]', doc)
    out = {}
    for k, rng in doc.items():
        try:
            key = parse_key(k)
            p = plants.base.param(key)
        except ValueError as exc:
            raise ConfigError(f'{where}.{k}: {exc}') from None
        _require(key.section == 'controller' and key.joint is None and p.element == 'double', f'{where}.{k}',
                 'a decimal controller key without [joint]', k)
        out[k] = _bounds(f'{where}.{k}', rng, '[low, high]')
    return out


def _bounds(where: str, rng: Any, what: str) -> tuple[float, float]:
    """A search range [low, high] with 0 < low < high (ConfigError naming ``where`` otherwise)."""
    _require(isinstance(rng, list) and len(rng) == 2 and all(isinstance(v, (int, float)) for v in rng)
             and 0 < rng[0] < rng[1], where, f'{what} with 0 < low < high', rng)
    return float(rng[0]), float(rng[1])


def _objective(path: str, doc: dict) -> Objective:
    weights = doc.get('weights', {'tracking.mae': 1.0, 'synchronization.mae': 1.0})
    _require(isinstance(weights, dict) and weights and all(
        k.count('.') == 1 and k.split('.')[0] in metrics.GROUPS and k.split('.')[1] in metrics.STATISTICS
        and isinstance(w, (int, float)) and w >= 0 for k, w in weights.items()), f'{path}: objective.weights',
        f'{{<group>.<stat>: weight ≥ 0}}, group one of {", ".join(metrics.GROUPS)}, stat one of '
        f'{", ".join(metrics.STATISTICS)}', weights)
    statistic = doc.get('statistic', 'mean')
    _require(statistic in STATISTICS, f'{path}: objective.statistic', f'one of {", ".join(STATISTICS)}', statistic)
    q = doc.get('quantile', 0.9)
    _require(isinstance(q, (int, float)) and 0 <= q <= 1, f'{path}: objective.quantile', 'a number in [0, 1]', q)
    return Objective(dict(weights), statistic, float(q))


def _constraints(path: str, doc: dict) -> dict:
    out = dict(CONSTRAINTS)
    for k, v in doc.items():
        _require(k in CONSTRAINTS, f'{path}: constraints.{k}', f'one of {", ".join(CONSTRAINTS)}', k)
        if k == 'no_trip':
            _require(isinstance(v, bool), f'{path}: constraints.{k}', 'true or false', v)
        elif k == 'ripple_rms' and isinstance(v, dict):
            _require(set(v) == {'relative'} and isinstance(v['relative'], (int, float)) and v['relative'] > 0,
                     f'{path}: constraints.{k}', '{relative: factor > 0} or a number', v)
        else:
            _require(isinstance(v, (int, float)) and not isinstance(v, bool), f'{path}: constraints.{k}',
                     'a number', v)
        out[k] = v
    return out


def _require(ok: bool, where: str, expected: str, got: Any) -> None:
    if not ok:
        raise ConfigError(f'{where}: expected {expected}, got {got!r}')
