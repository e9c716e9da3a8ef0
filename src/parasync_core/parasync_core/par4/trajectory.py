"""The Par4 reference (001 Section 4.2): "a circle trajectory, as calculated using expression (38) … 40 s …
operating frequency 0.2π … radius 100 mm". Expression 38 is missing from the paper; the choice made here:

    X = c_X + r cos(ω t + φ),  Y = c_Y + r sin(ω t + φ),  Z = c_Z,  θ = θ₀

a horizontal circle, ω = 0.2π rad/s (one turn per 10 s, four in 40 s), centred at (0, −h/2, −0.5) m: at
Y = −h/2 the four ball pairs sit symmetrically about the base axis, so the four joints follow the same angle
profile a quarter turn apart (q between 6° and 35° below the horizontal at Z = −0.5 m, well inside the
workspace), and θ₀ = 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Par4Circle:
    """Horizontal circle at constant height and platform angle; lengths in m, angles in rad, ω in rad/s."""

    center: tuple[float, float, float] = (0.0, -0.04, -0.5)
    radius: float = 0.1
    angular_frequency: float = 0.2 * np.pi
    phase: float = 0.0
    theta: float = 0.0

    def sample(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose P_d, Ṗ_d, P̈_d = (X, Y, Z, θ) and derivatives at time(s) ``t`` [s]; shapes (..., 4)."""
        t = np.asarray(t, dtype=float)
        w, r = self.angular_frequency, self.radius
        c, s = np.cos(w * t + self.phase), np.sin(w * t + self.phase)
        zero, one = np.zeros_like(t), np.ones_like(t)
        x = np.stack([self.center[0] + r * c, self.center[1] + r * s, self.center[2] * one, self.theta * one], -1)
        xd = np.stack([-r * w * s, r * w * c, zero, zero], -1)
        xdd = np.stack([-r * w * w * c, -r * w * w * s, zero, zero], -1)
        return x, xd, xdd
