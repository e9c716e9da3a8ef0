"""Fixed-step integration."""
from __future__ import annotations

from typing import Callable

import numpy as np


def rk4(f: Callable[[np.ndarray], np.ndarray], y: np.ndarray, h: float, steps: int = 1) -> np.ndarray:
    """``steps`` classical Runge–Kutta 4 steps of size ``h`` for the autonomous ODE ẏ = f(y)."""
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y
