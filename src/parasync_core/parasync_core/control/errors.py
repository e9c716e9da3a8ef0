"""Error shaping for N joints in adjacent ring order.

tracking        e = q_d − q                                   (000 eq. 15, 001 eq. 18)
synchronization e_s,i = e_i − e_(i+1 mod N),  e_s = T e         (000 eq. 18, 001 eq. 11–12)
deviation       c_i = e_s,i − e_s,(i−1 mod N),  c = (I − Pᵀ) T e (000 eq. 21; for N = 3, c = (2e1−e2−e3, …))
cross-coupled   E = (I + βT) e,  Ė = (I + βT) ė                (001 eq. 13–15)
coupling        e_c = e + B ∫c dt,  ė_c = ė + B c              (000 eq. 20–23)

A shaper is a small stateful object: ``shape(e, ė, dt) -> Shaped``; it never reads a clock.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def sync_matrix(n: int) -> np.ndarray:
    """T with (T e)_i = e_i − e_(i+1 mod n); for n = 4 it is the matrix of 001 eq. 12."""
    return np.eye(n) - np.roll(np.eye(n), 1, axis=1)


def synchronization_error(e: np.ndarray) -> np.ndarray:
    """e_s,i = e_i − e_(i+1 mod N) along the last axis (000 eq. 18, 001 eq. 11)."""
    return e - np.roll(e, -1, axis=-1)


def sync_deviation(es: np.ndarray) -> np.ndarray:
    """c_i = e_s,i − e_s,(i−1 mod N) along the last axis (000 eq. 21)."""
    return es - np.roll(es, 1, axis=-1)


@dataclass(frozen=True)
class Shaped:
    """Shaped errors handed to the feedback law: E, Ė (what PD acts on) and c (000 eq. 21)."""

    E: np.ndarray
    Ed: np.ndarray
    c: np.ndarray


class TrackingError:
    """E = e, Ė = ė (independent joints: PD, APD–DC). c is reported for completeness."""

    def reset(self) -> None:
        pass

    def shape(self, e: np.ndarray, ed: np.ndarray, dt: float) -> Shaped:
        return Shaped(e, ed, sync_deviation(synchronization_error(e)))


class CrossCoupledError:
    """E = (I + βT) e, Ė = (I + βT) ė, with β diagonal (001 eq. 13–15)."""

    def __init__(self, beta: np.ndarray):
        beta = np.asarray(beta, dtype=float)
        self.S = np.eye(beta.size) + np.diag(beta) @ sync_matrix(beta.size)

    def reset(self) -> None:
        pass

    def shape(self, e: np.ndarray, ed: np.ndarray, dt: float) -> Shaped:
        return Shaped(self.S @ e, self.S @ ed, sync_deviation(synchronization_error(e)))


class CouplingIntegralError:
    """e_c = e + B ∫₀ᵗ c dω, ė_c = ė + B c, B = diag(b) (000 eq. 20–23).

    The integral is accumulated by the rectangle rule including the current sample:
    I_k = I_(k−1) + c_k Δt (so on the first tick e_c = e + B c Δt).
    """

    STATE = ('integral',)   # kept by Controller.retune; everything else is a gain

    def __init__(self, b: np.ndarray):
        self.b = np.asarray(b, dtype=float)
        self.integral = np.zeros_like(self.b)

    def reset(self) -> None:
        self.integral = np.zeros_like(self.b)

    def shape(self, e: np.ndarray, ed: np.ndarray, dt: float) -> Shaped:
        c = sync_deviation(synchronization_error(e))
        self.integral = self.integral + c * dt
        return Shaped(e + self.b * self.integral, ed + self.b * c, c)
