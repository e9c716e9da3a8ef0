"""A controller = error shaping + feedback + compensation; each paper's law is a configuration of parts.

``Controller.step(q_measured, reference, dt) -> command`` is the whole interface: it holds its own state
(previous encoder samples, integrals, previous command), never reads a clock, and is the same object under the
rclpy controller node and in the in-process runner.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .compensation import Sample
from .errors import Shaped


@dataclass(frozen=True)
class Reference:
    """Desired motion at one tick: joint space always, task space where a compensation needs it."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    x: np.ndarray | None = None
    xd: np.ndarray | None = None
    xdd: np.ndarray | None = None


class BackwardDifference:
    """Velocity and acceleration from encoder positions only (the cabinet has no tachometer).

    q̇_k = (q_k − q_(k−1)) / Δt and q̈_k = (q_k − 2 q_(k−1) + q_(k−2)) / Δt². Before enough samples exist the
    missing differences are zero (the cabinet starts its differentiator from rest).
    """

    def __init__(self) -> None:
        self.history: list[np.ndarray] = []

    def reset(self) -> None:
        self.history = []

    def update(self, q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        self.history = ([q] + self.history)[:3]
        h = self.history
        qd = (h[0] - h[1]) / dt if len(h) > 1 else np.zeros_like(q)
        qdd = (h[0] - 2.0 * h[1] + h[2]) / dt ** 2 if len(h) > 2 else np.zeros_like(q)
        return qd, qdd


class Controller:
    """command = clip(feedback(shaper(e, ė)) + compensation(sample, previous command), ±limit)."""

    def __init__(self, shaper, feedback, compensation, command_limit: np.ndarray | float = np.inf,
                 name: str = 'custom'):
        self.shaper = shaper
        self.feedback = feedback
        self.compensation = compensation
        self.command_limit = np.asarray(command_limit, dtype=float)
        self.name = name
        self.diff = BackwardDifference()
        self.previous_command: np.ndarray | None = None
        self.last_shaped: Shaped | None = None

    def reset(self) -> None:
        self.shaper.reset()
        self.compensation.reset()
        self.diff.reset()
        self.previous_command = None
        self.last_shaped = None

    def retune(self, new: 'Controller') -> None:
        """Take over the gains of ``new`` (same law) and keep this controller's state: the encoder history,
        the previous command and each part's ``STATE`` attributes (e.g. the integral of c). A gain change during
        a run therefore acts from the next tick on without a reset transient."""
        if self.name != new.name:
            raise ValueError(f'cannot retune {self.name} with the gains of {new.name}')
        for mine, theirs in ((self.shaper, new.shaper), (self.feedback, new.feedback),
                             (self.compensation, new.compensation)):
            keep = getattr(mine, 'STATE', ())
            mine.__dict__.update({k: v for k, v in vars(theirs).items() if k not in keep})
        self.command_limit = new.command_limit

    def step(self, q: np.ndarray, ref: Reference, dt: float) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        qd, qdd = self.diff.update(q, dt)
        if self.previous_command is None:
            self.previous_command = np.zeros_like(q)
        shaped = self.shaper.shape(ref.q - q, ref.qd - qd, dt)
        sample = Sample(q, qd, qdd, ref.q, ref.qd, ref.qdd, ref.x, ref.xd, ref.xdd)
        u = self.feedback(shaped) + self.compensation(sample, self.previous_command)
        u = np.clip(u, -self.command_limit, self.command_limit)
        self.previous_command = u
        self.last_shaped = shaped
        return u
