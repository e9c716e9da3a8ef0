"""Compensation terms added to the feedback: model-based dynamics, time-delay estimation, or none."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..tapmp import dynamics as dyn
from ..tapmp import kinematics as kin


@dataclass(frozen=True)
class Sample:
    """What a compensation may use at one tick (measured and desired; SI)."""

    q: np.ndarray        # measured joint positions
    qd: np.ndarray       # joint velocities from backward differences of q
    qdd: np.ndarray      # joint accelerations from backward differences, centred one tick back (t − Ts)
    q_ref: np.ndarray
    qd_ref: np.ndarray
    qdd_ref: np.ndarray
    x_ref: np.ndarray | None = None
    xd_ref: np.ndarray | None = None
    xdd_ref: np.ndarray | None = None


class NoCompensation:
    """u_comp = 0 (PD, SPD)."""

    def reset(self) -> None:
        pass

    def __call__(self, s: Sample, previous_command: np.ndarray) -> np.ndarray:
        return np.zeros_like(s.q)


class TapmpDynamicsCompensation:
    """u_comp = K_T u_d with u_d = J⁻ᵀ(x)(M(x) ẍ_d + C(x, ẋ) ẋ_d + G(x)) (000 eq. 25–26, 38–39).

    x = FK(q) and ẋ = J⁻¹(x) q̇ come from the encoders (eq. 1, 3); ẋ_d, ẍ_d from the task-space reference.
    ``params`` are the controller's identified parameters, not the plant's true ones.
    """

    def __init__(self, K_T: np.ndarray, params: dyn.TapmpParams, model: str = 'eq13'):
        self.K_T = np.asarray(K_T, dtype=float)
        self.params = params
        self.model = model

    def reset(self) -> None:
        pass

    def __call__(self, s: Sample, previous_command: np.ndarray) -> np.ndarray:
        if s.xd_ref is None or s.xdd_ref is None:
            raise ValueError('dynamics compensation needs the task-space reference (ẋ_d, ẍ_d)')
        x = kin.forward(s.q, self.params.L1)
        xd = np.linalg.solve(kin.jacobian(x, self.params.L1), s.qd)
        return self.K_T * dyn.feedforward(x, xd, s.xd_ref, s.xdd_ref, self.params, self.model)


def tde_condition(M: np.ndarray, M_bar: np.ndarray) -> float:
    """‖I − M⁻¹ M̄‖₂ (001 eq. 25, the stability condition of Hsia and Gao [37]; the TDE needs it < 1).

    Eq. 25 as printed reads ‖I − M⁻¹M‖, which is 0 for any M: the bar of M̄ is lost, restored here. ``M`` is
    the robot's joint-space inertia in command units (command per rad/s² or m/s²), ``M_bar`` the diagonal of M̄;
    the norm is the spectral norm (largest singular value).
    """
    return float(np.linalg.norm(np.eye(len(M_bar)) - np.linalg.solve(M, np.diag(M_bar)), 2))


class TimeDelayEstimation:
    """u_comp = M̄ q̈_d + N̂,  N̂ = τ_(t−L) − M̄ q̈_(t−L)  with L = Ts (001 eq. 19, 22).

    τ_(t−L) is the previous command after the controller's own saturation, q̈_(t−L) the backward second
    difference (q_k − 2 q_(k−1) + q_(k−2)) / Ts². Eq. 23 as printed multiplies the TDE term by M̄ a second time;
    eq. 19 and 22 (τ = M̄ u + N̂) show that is a typo, and this follows eq. 19/22. With the feedback gains set to
    M̄ K_P*, M̄ K_D*, this compensation completes SPD–TDE: τ = M̄ (q̈_d + K_D* Ė + K_P* E) + N̂.
    """

    def __init__(self, M_bar: np.ndarray):
        self.M_bar = np.asarray(M_bar, dtype=float)

    def reset(self) -> None:
        pass

    def __call__(self, s: Sample, previous_command: np.ndarray) -> np.ndarray:
        return self.M_bar * s.qdd_ref + previous_command - self.M_bar * s.qdd
