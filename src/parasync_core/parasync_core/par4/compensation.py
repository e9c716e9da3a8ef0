"""Model-based dynamics compensation on the Par4: SC–DC and APD–DC of 000 (eq. 25–26, 38–39) on the robot of 001.

000's u_d = J⁻ᵀ(x)(M(x) ẍ_d + C(x, ẋ) ẋ_d + G(x)) in the Par4's task-space model (:mod:`.dynamics`),
(Kᵀ I K + D) P̈ + Kᵀ I κ(P, Ṗ) + Kᵀ G_q + G_D = Kᵀ τ, solved for τ at the desired acceleration:

    τ_d = I (K P̈_d + κ(P, Ṗ_d)) + G_q(q) + Jᵀ (D P̈_d + G_D)      [N·m],   u_d = K_T τ_d / (n k_V)   [V]

at the measured pose P = FK(q) (Newton, warm-started at the previous tick's pose). The Par4's velocity terms are
a quadratic form κ(P, Ṗ) without a factored C; κ(P, Ṗ_d) — the desired velocity in both slots, where eq. 26 has
C(x, ẋ) ẋ_d — keeps the encoders' backward differences out of the feedforward. ``model`` is the controller's
nominal robot, not the plant's true one.
"""
from __future__ import annotations

import numpy as np

from ..control.compensation import Sample
from . import dynamics as dyn
from . import kinematics as kin


class Par4DynamicsCompensation:
    """u_comp = K_T τ_d / (n k_V) (module doc)."""

    STATE = ('pose',)   # the FK warm start survives a gain change (Controller.retune)

    def __init__(self, K_T: np.ndarray, model: dyn.Par4Model):
        self.K_T = np.asarray(K_T, dtype=float)
        self.model = model
        self.pose: np.ndarray | None = None

    def reset(self) -> None:
        self.pose = None

    def __call__(self, s: Sample, previous_command: np.ndarray) -> np.ndarray:
        if s.xd_ref is None or s.xdd_ref is None:
            raise ValueError('dynamics compensation needs the task-space reference (Ṗ_d, P̈_d)')
        m, g = self.model, self.model.geometry
        guess = s.x_ref if self.pose is None else self.pose
        self.pose = kin.forward(s.q, g, guess)
        q, K, _, kappa = kin.motion_terms(self.pose, s.xd_ref, g)
        D = dyn.plate_matrix(m.body)
        weight = np.array([0.0, 0.0, m.body.platform_mass * m.body.g, 0.0])
        tau = (dyn.joint_inertia(m.body, m.drive, g) * (K @ s.xdd_ref + kappa) + dyn.joint_gravity(q, m.body, g)
               + kin.jacobian(self.pose, g).T @ (D @ s.xdd_ref + weight))
        return self.K_T * tau / m.drive.arm_torque_per_volt
