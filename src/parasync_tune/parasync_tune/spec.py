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

"""A sweep described in YAML, read and checked before any run starts.

::

    base: [../config/tapmp_sim.yaml, ../config/laws/sc_dc.yaml]   # parameter files, relative to this file
    set: {shared.duration: 1.0}          # fixed for every run (optional)
    design: lhs                          # grid | random | lhs
    samples: 64                          # random, lhs
    seed: 1
    engine: numba                        # numba | numpy (the same numbers)
    vary:                                # keys: parasync_tune.variation
      plant.body.m2:  {range: [0.95, 1.05], scale: true}
      plant.viscous:  {range: [0.5, 2.0], scale: true, log: true}
      plant.command_delay: {values: [1, 2]}
      plant.seed:     {range: [1, 100000]}
    metrics: [tracking, synchronization.mae, ripple]   # column prefixes to keep (default: all)
    linear: true                         # also the linearized loop's stability and margins (loop.* columns)
    plots:                               # PNGs written when the sweep is complete
      - {metric: tracking.mae.2, x: plant.body.m2}
      - {metric: ripple.rms.1, x: plant.viscous, y: plant.body.m2}

Every mistake is refused with one line naming the file and the key; every run's configuration is then validated
as ``parasync-sim --check`` validates one (:func:`parasync_tune.sweep.check`), so a sweep never stops half way on
a bad value.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from parasync_core.kernels import ENGINES
from parasync_core.params.reader import ConfigError, Overlay, read_yaml

from .design import DESIGNS, Dimension, points
from .variation import Base, parse_key

TOP_KEYS = ('base', 'set', 'design', 'samples', 'seed', 'engine', 'vary', 'metrics', 'linear', 'plots')
DIM_KEYS = ('values', 'range', 'steps', 'log', 'scale')


@dataclass(frozen=True)
class Plot:
    metric: str
    x: str
    y: str | None = None


@dataclass
class Sweep:
    """A checked sweep: its base files (held in memory, so workers need no files), fixed and varied keys."""

    path: str
    doc: dict                      # the description as written, for the output's record
    base: Base
    fixed: dict
    dims: list[Dimension]
    design: str
    samples: int
    seed: int
    engine: str
    metrics: tuple[str, ...]
    plots: list[Plot] = field(default_factory=list)
    linear: bool = False

    @property
    def digest(self) -> str:
        """What decides every row: the base files' contents and the description (a resumed sweep must match)."""
        sweep = {k: v for k, v in self.doc.items() if k not in ('plots', 'base')}
        text = json.dumps({'base': [f.doc for f in self.base.files], 'sweep': sweep}, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def points(self) -> list[tuple]:
        return points(self.design, self.dims, self.samples, self.seed)

    def overlay(self, run: int, point: tuple) -> Overlay:
        sample = {**{parse_key(k): v for k, v in self.fixed.items()}, **{d.key: v for d, v in zip(self.dims, point)}}
        scale = {d.key: d.scale for d in self.dims}
        return self.base.overlay(f'{self.path}#run{run}', sample, scale)

    def inputs(self, point: tuple) -> dict[str, Any]:
        """The row's input columns: each varied key's value as drawn (a factor where ``scale``)."""
        return {d.key.text: v for d, v in zip(self.dims, point)}

    def keep(self, column: str) -> bool:
        return not self.metrics or any(column == m or column.startswith(m + '.') for m in self.metrics)


def load(path: str | Path) -> Sweep:
    """Read and check a sweep description (ConfigError: one line naming the file and the key)."""
    return from_doc(str(path), read_yaml(path))


def from_doc(path: str, doc: Any, prefix: str = '') -> Sweep:
    """A sweep from its description ``doc``, as read from ``path`` (relative base files are found beside it;
    ``prefix``: where in that file the description's keys sit, for messages)."""
    where = lambda key: f'{path}: {prefix}{key}'  # noqa: E731
    if not isinstance(doc, dict):
        raise ConfigError(f'{path}: expected a mapping with keys {", ".join(TOP_KEYS)}')
    for key in doc:
        if key not in TOP_KEYS:
            raise ConfigError(f'{where(key)}: unknown key (expected one of {", ".join(TOP_KEYS)})')
    files = _base_files(path, doc.get('base'))
    try:
        base = Base(files)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    design = doc.get('design', 'grid')
    _require(design in DESIGNS, where('design'), f'one of {", ".join(DESIGNS)}', design)
    samples, seed = doc.get('samples', 1), doc.get('seed', 0)
    _require(isinstance(samples, int) and samples >= 1, where('samples'), 'an integer ≥ 1', samples)
    _require(isinstance(seed, int) and seed >= 0, where('seed'), 'an integer ≥ 0', seed)
    engine = doc.get('engine', 'numba')
    _require(engine in ENGINES, where('engine'), f'one of {", ".join(ENGINES)}', engine)
    vary = doc.get('vary') or {}
    _require(isinstance(vary, dict), where('vary'), 'a mapping of keys', vary)
    dims = [_dimension(base, where(f'vary.{k}'), k, v) for k, v in vary.items()]
    fixed = doc.get('set') or {}
    _require(isinstance(fixed, dict), where('set'), 'a mapping of keys to values', fixed)
    for k in fixed:
        _check_key(base, where(f'set.{k}'), k)
    metrics = doc.get('metrics') or []
    _require(isinstance(metrics, list) and all(isinstance(m, str) for m in metrics), where('metrics'),
             'a list of column prefixes', metrics)
    linear = doc.get('linear', False)
    _require(isinstance(linear, bool), where('linear'), 'true or false', linear)
    sweep = Sweep(path, doc, base, fixed, dims, design, samples, seed, engine, tuple(metrics), [], linear)
    sweep.plots = [_plot(where(f'plots[{i}]'), p, sweep) for i, p in enumerate(doc.get('plots') or [])]
    return sweep


def _base_files(path: str, base: Any) -> list[Overlay]:
    _require(isinstance(base, list) and base and all(isinstance(b, str) for b in base), f'{path}: base',
             'a list of parameter files', base)
    here = Path(path).resolve().parent
    files = [str((here / b).resolve()) if not Path(b).is_absolute() else b for b in base]
    return [Overlay(f, read_yaml(f)) for f in files]


def _dimension(base: Base, where: str, text: str, spec: Any) -> Dimension:
    _require(isinstance(spec, dict), where, 'a mapping with values or range', spec)
    for k in spec:
        _require(k in DIM_KEYS, f'{where}.{k}', f'one of {", ".join(DIM_KEYS)}', k)
    key = _check_key(base, where, text)
    param = base.param(key)
    values, rng = spec.get('values'), spec.get('range')
    _require((values is None) != (rng is None), where, 'either values or range', spec)
    scale, log = bool(spec.get('scale', False)), bool(spec.get('log', False))
    _require(not scale or param.element == 'double', f'{where}.scale', 'a decimal parameter to scale', param.type)
    if values is not None:
        _require(isinstance(values, list) and values, f'{where}.values', 'a non-empty list', values)
        return Dimension(key, tuple(values), scale=scale)
    _require(isinstance(rng, list) and len(rng) == 2 and all(isinstance(v, (int, float)) for v in rng)
             and rng[0] < rng[1], f'{where}.range', '[low, high] with low < high', rng)
    _require(not log or rng[0] > 0, f'{where}.log', 'a range above 0', rng)
    steps = spec.get('steps', 0)
    _require(isinstance(steps, int) and steps >= 0, f'{where}.steps', 'an integer ≥ 0', steps)
    return Dimension(key, (), float(rng[0]), float(rng[1]), steps, log, scale, param.element == 'integer')


def _check_key(base: Base, where: str, text: str):
    try:
        key = parse_key(text)
        base.param(key)
    except ValueError as exc:
        raise ConfigError(f'{where}: {exc}') from None
    return key


def _plot(where: str, p: Any, sweep: Sweep) -> Plot:
    """A plot whose axes are varied keys and whose metric the sweep's table will have (kept by ``metrics``;
    ``loop.*`` only with ``linear``), so a misspelt figure is refused before any run."""
    _require(isinstance(p, dict) and set(p) <= {'metric', 'x', 'y'} and 'metric' in p and 'x' in p, where,
             'a mapping {metric, x[, y]}', p)
    metric = p['metric']
    _require(isinstance(metric, str) and sweep.keep(metric), f'{where}.metric',
             f'a column the metrics list keeps ({", ".join(sweep.metrics)})', metric)
    _require(not metric.startswith('loop.') or sweep.linear, f'{where}.metric', 'a loop column with linear: true',
             metric)
    varied = [d.key.text for d in sweep.dims]
    for axis in ('x', 'y'):
        _require(axis not in p or p[axis] in varied, f'{where}.{axis}', f'a varied key ({", ".join(varied)})',
                 p.get(axis))
    return Plot(p['metric'], p['x'], p.get('y'))


def _require(ok: bool, where: str, expected: str, got: Any) -> None:
    if not ok:
        raise ConfigError(f'{where}: expected {expected}, got {got!r}')


def dump(sweep: Sweep) -> str:
    """The record of a sweep kept beside its rows: the description, the digest and the base files' contents."""
    return yaml.safe_dump({'digest': sweep.digest, 'sweep': sweep.doc,
                           'base': {f.name: f.doc for f in sweep.base.files}}, sort_keys=False)
