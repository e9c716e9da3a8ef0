"""Feedback laws acting on shaped errors; outputs in command units (N for the TAPMP in SI)."""
from __future__ import annotations

import numpy as np

from .errors import Shaped


class PDFeedback:
    """u_fb = K_p E + K_d Ė — APD–DC's k_p e + k_v ė (000 eq. 38), PD and SPD (001 eq. 17)."""

    def __init__(self, kp: np.ndarray, kd: np.ndarray):
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)

    def __call__(self, s: Shaped) -> np.ndarray:
        return self.kp * s.E + self.kd * s.Ed


class SyncFeedback:
    """u_fb = Λ_v n + Λ_p c with n = ė_c + D e_c — the feedback part of SC–DC (000 eq. 24–25).

    Expanded, Λ_v D is the stiffness on the coupling error and Λ_v the damping: with the eq. 40 gains,
    Λ_v D = 3.0e4 N/m against APD–DC's k_p = Λ_p = 8.0e3 N/m (eq. 41), so part of SC–DC's advantage in the
    paper's comparison is stiffness, not synchronization.
    """

    def __init__(self, lambda_v: np.ndarray, lambda_p: np.ndarray, D: np.ndarray):
        self.lambda_v = np.asarray(lambda_v, dtype=float)
        self.lambda_p = np.asarray(lambda_p, dtype=float)
        self.D = np.asarray(D, dtype=float)

    def __call__(self, s: Shaped) -> np.ndarray:
        n = s.Ed + self.D * s.E
        return self.lambda_v * n + self.lambda_p * s.c
