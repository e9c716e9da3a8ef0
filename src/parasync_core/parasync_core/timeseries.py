"""The full time series of one run, as arrays (the in-process runner's output, the analysis' input)."""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class TimeSeries:
    """Per-tick records, tick k at t_k = k Ts, k = 0 … N−1 (SI units).

    q_meas     encoder readings at t_k                      (N, n)  m
    q_ref…     joint reference at t_k and its derivatives   (N, n)  m, m/s, m/s²
    x_ref…     task reference at t_k and its derivatives    (N, 3)  m, m, rad (and rates)
    command    controller output answering sample k         (N, n)  command units
    applied    motor force applied over [t_k, t_(k+1))      (N, n)  N
    x_true     true task pose at t_k (simulation only)      (N, 3)
    """

    t: np.ndarray
    q_meas: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    qdd_ref: np.ndarray
    x_ref: np.ndarray
    xd_ref: np.ndarray
    xdd_ref: np.ndarray
    command: np.ndarray
    applied: np.ndarray
    x_true: np.ndarray
    meta: dict = field(default_factory=dict)

    def save(self, path: str | Path) -> None:
        arrays = {f.name: getattr(self, f.name) for f in fields(self) if f.name != 'meta'}
        np.savez_compressed(path, meta=json.dumps(self.meta), **arrays)

    @classmethod
    def load(cls, path: str | Path) -> 'TimeSeries':
        with np.load(path) as z:
            kw = {f.name: z[f.name] for f in fields(cls) if f.name != 'meta'}
            return cls(meta=json.loads(str(z['meta'])), **kw)

    def asdict(self) -> dict:
        return asdict(self)
