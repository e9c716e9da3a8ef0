"""The sampled time-delay loop, linearized: a discrete-time stability check beside 001's eq. 25 (start-up code).

Eq. 25 (‖I − M⁻¹M̄‖ < 1, :func:`.compensation.tde_condition`) is Hsia and Gao's continuous-time condition for an
estimate that arrives at once. On the cabinet the estimate is one servo period old (L = Ts), each joint's command
waits d_i periods before its amplifier applies it, and the plant is sampled with a zero-order hold; eq. 25 says
nothing about that loop (on 001's robot without friction it holds at 0.976 while the loop diverges). This module
computes the eigenvalues of that loop instead, all joints together:

    plant     M q̈ + C q̇ = τ_applied,  τ_applied,i(t) = τ_i(t − d_i Ts), held over each period (ZOH, exact)
    law       τ_k = −K_p q_k − K_d (q_k − q_(k−1)) / Ts − M̄ (q_k − 2 q_(k−1) + q_(k−2)) / Ts² + τ_(k−1)

(001 eq. 19–22 with L = Ts, regulating to q_d = 0: the reference enters linearly and does not move the poles).
K_p, K_d are the law's feedback on the joint errors as matrices (:func:`feedback_matrices`: SPD–TDE's
M̄ K_P* (I + βT), M̄ K_D* (I + βT) of 001 eq. 13–20; SC–TDE's Λv D + Λp (deviation), Λv of 000 eq. 21–25 without
the slow integral B ∫c). The state is (q_k, q̇_k, q_(k−1), q_(k−2), τ_(k−1), …, τ_(k−max(d, 1))); the loop is
stable when its spectral radius ρ < 1.

Choices, where 001 gives nothing to go on: M is the rig's joint-space inertia at each checked pose of the path
(the worst pose counts); C is the drive train's viscous friction only — the smooth Coulomb term adds the damping
F_c/v_s · sech²(q̇/v_s) ≥ 0, which vanishes at speed, so leaving it out is the cautious side; the velocity terms
of the dynamics and gravity do not enter a linearization about slow motion. It reads the plant's true rig: a
design check of a configured run, not something the controller knows.
"""
from __future__ import annotations

import math

import numpy as np


def expm(X: np.ndarray) -> np.ndarray:
    """e^X by scaling and squaring with a 20-term Taylor series (small matrices, start-up code)."""
    norm = float(np.max(np.sum(np.abs(X), axis=0)))
    s = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0 else 0
    Y = X / float(2 ** s)
    out, term = np.eye(len(X)), np.eye(len(X))
    for j in range(1, 21):
        term = term @ Y / j
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def zoh(M: np.ndarray, c, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Φ, Γ of M q̈ + diag(c) q̇ = τ over one period with τ held: (q, q̇)_(k+1) = Φ (q, q̇)_k + Γ τ_k."""
    n = len(c)
    Mi = np.linalg.inv(M)
    X = np.zeros((3 * n, 3 * n))
    X[:n, n:2 * n] = np.eye(n)
    X[n:2 * n, n:2 * n] = -Mi @ np.diag(c)
    X[n:2 * n, 2 * n:] = Mi
    E = expm(X * ts)
    return E[:2 * n, :2 * n], E[:2 * n, 2 * n:]


def tde_loop(M: np.ndarray, c, ts: float, delays, M_bar, Kp: np.ndarray, Kd: np.ndarray) -> np.ndarray:
    """The closed-loop matrix (module doc): M, c, M̄, K_p, K_d in command units (command per rad/s², per rad/s,
    per rad; or per m/s², m/s, m), ``delays`` d_i in ticks."""
    n = len(c)
    depth = max(max(int(d) for d in delays), 1)         # τ_(k−1) … τ_(k−depth)
    size = (4 + depth) * n
    blk = lambda b: slice(b * n, (b + 1) * n)            # noqa: E731  q, q̇, q_(k−1), q_(k−2), τ_(k−1), …
    Mb = np.diag(M_bar)
    tau = np.zeros((n, size))                           # τ_k as rows over the state
    tau[:, blk(0)] = -(Kp + Kd / ts + Mb / (ts * ts))
    tau[:, blk(2)] = Kd / ts + 2.0 * Mb / (ts * ts)
    tau[:, blk(3)] = -Mb / (ts * ts)
    tau[:, blk(4)] = np.eye(n)
    applied = np.zeros((n, size))
    for i, d in enumerate(delays):
        applied[i] = tau[i] if d == 0 else np.eye(size)[(3 + int(d)) * n + i]
    phi, gamma = zoh(M, c, ts)
    A = np.zeros((size, size))
    A[:2 * n, :2 * n] = phi
    A[:2 * n] += gamma @ applied
    A[blk(2), blk(0)] = A[blk(3), blk(2)] = np.eye(n)   # q_k → q_(k−1) → q_(k−2)
    A[blk(4)] = tau                                     # τ_k → τ_(k−1)
    for b in range(5, 4 + depth):                       # τ_(k−j) → τ_(k−j−1)
        A[blk(b), blk(b - 1)] = np.eye(n)
    return A


def spectral_radius(A: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def ring(n: int) -> tuple[np.ndarray, np.ndarray]:
    """T with e_s = T e (000 eq. 18, 001 eq. 12) and the deviation matrix with c = T_c e (000 eq. 21)."""
    P = np.roll(np.eye(n), 1, axis=1)                   # (P e)_i = e_(i+1 mod n)
    T = np.eye(n) - P
    return T, (np.eye(n) - P.T) @ T


def feedback_matrices(law, gains) -> tuple[np.ndarray, np.ndarray]:
    """K_p, K_d on the joint errors of a law's shaper and feedback (``law``: its registry entry; ``gains``: its
    ``law_gains``), in command units."""
    fb, sh = gains.feedback, gains.shaper
    T, Tc = ring(len(gains.limit))
    S = np.eye(len(T)) + np.diag(sh.beta) @ T if law.shaper == 'cross_coupled' else np.eye(len(T))
    if law.feedback == 'sync':                          # Λv (ė_c + D e_c) + Λp c, e_c ≈ e (B ∫c is slow)
        return np.diag(fb.lambda_v * fb.D) @ S + np.diag(fb.lambda_p) @ Tc, np.diag(fb.lambda_v) @ S
    return np.diag(fb.kp) @ S, np.diag(fb.kd) @ S


def run_radius(plant, controller) -> float:
    """ρ of a run (a ``PlantSetup`` and the ``ControllerSetup`` of a time-delay law), the worst over the path's
    checked poses: M the rig's joint-space inertia in command units (the platform's ``command_mass_matrix`` of
    the plant's true body), c its viscous friction over the effort per command unit (amplifier gain × gear
    ratio), d its command delays."""
    p, platform = plant.params, plant.platform
    body = p.field('body')
    damping = np.asarray(p.viscous) / (np.asarray(p.gain) * np.asarray(p.ratio))
    Kp, Kd = feedback_matrices(controller.law, controller.gains)
    M_bar = controller.gains.compensation.M_bar
    return max(spectral_radius(tde_loop(platform.command_mass_matrix(body, x), damping, p.servo_period, p.delay,
                                        M_bar, Kp, Kd)) for x in platform.check_poses(plant.trajectory))
