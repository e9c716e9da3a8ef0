"""Desired motions with analytic derivatives.

TAPMP (000 Sections 5.2 and 6.2): an XZ circle centred at (0, −0.01) m of radius 0.01 m and a 5° sine on B.
The paper states neither the circle's start angle nor the B phase. Defaults chosen here:

    X = c_X + r sin θ,  Z = c_Z + r cos θ,  θ = 2π f t + θ₀,  θ₀ = 0
    B = A sin(2π f_B t + φ_B),  φ_B = 0

so at t = 0 the platform is at its home pose x = (0, 0, 0) (the top of the circle) with velocity
(2π f r, 0, 2π f_B A). The plant starts on the trajectory with that velocity by default
(``plant.start: on_trajectory``); starting at rest instead gives a start transient that dominates the MAE.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CircleSine:
    """XZ circle plus a sine on B; all angles in rad, frequencies in Hz, lengths in m."""

    center: tuple[float, float] = (0.0, -0.01)
    radius: float = 0.01
    frequency: float = 0.4
    circle_phase: float = 0.0
    b_amplitude: float = np.deg2rad(5.0)
    b_frequency: float = 0.4
    b_phase: float = 0.0

    def sample(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Task-space x_d, ẋ_d, ẍ_d at time(s) ``t`` [s]; shapes (..., 3)."""
        t = np.asarray(t, dtype=float)
        w, wb = 2.0 * np.pi * self.frequency, 2.0 * np.pi * self.b_frequency
        th, ph = w * t + self.circle_phase, wb * t + self.b_phase
        r, A = self.radius, self.b_amplitude
        x = np.stack([self.center[0] + r * np.sin(th), self.center[1] + r * np.cos(th), A * np.sin(ph)], -1)
        xd = np.stack([r * w * np.cos(th), -r * w * np.sin(th), A * wb * np.cos(ph)], -1)
        xdd = np.stack([-r * w ** 2 * np.sin(th), -r * w ** 2 * np.cos(th), -A * wb ** 2 * np.sin(ph)], -1)
        return x, xd, xdd
