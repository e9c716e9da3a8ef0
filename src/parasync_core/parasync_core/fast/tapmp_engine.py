"""Fused TAPMP engine: plant (RK4) + controller + reference in one numba-compiled loop (issue 7).

The reference numpy path (``runner.run(cfg)``: :mod:`parasync_core.plant`, :mod:`parasync_core.control`,
:mod:`parasync_core.tapmp`) stays the definition; this module compiles the *same* equations, written out for
3×3 scalars so that the servo loop allocates nothing:

- plant: M(x) ẍ + C(x, ẋ) ẋ + G = Jᵀ (f + f_friction), 000 eq. 11–14, with M, C in the ``'exact'`` Lagrangian form
  (diag(mp, mp, Iy) + Jᵀ diag(m) J, Jᵀ diag(m) J̇) or eq. 13 as printed (``tapmp/dynamics.py``); J, J̇ of eq. 3–4,
  IK of eq. 2 (``tapmp/kinematics.py``); friction −c_v q̇ − F_c tanh(q̇ / v_s), amplifier clip(κ u, ±f_max),
  command delay d, RK4 with ``substeps`` steps, encoder noise then quantization (``plant.py``);
- controller: backward differences, tracking / cross-coupled (001 eq. 13–15) / coupling-integral (000 eq. 20–23)
  error shaping, PD (000 eq. 38, 001 eq. 17) or SC feedback (000 eq. 24–25), dynamics compensation
  u_d = J⁻ᵀ(M ẍ_d + C ẋ_d + G) with x = FK(q) (000 eq. 1, 25–26, 39) or TDE (001 eq. 19, 22), command clip
  (``control/*.py``). Which parts run is read from the reference objects ``config.build_controller`` builds,
  so every law of ``config.LAWS`` is covered;
- reference and start state: computed by the reference code itself (``runner.reference_arrays``,
  ``runner.start_state``), and the encoder noise is drawn with the same ``numpy.random.Generator`` calls in the
  same order (one ``rng.normal(0, σ, (N, 3))`` gives exactly the N successive ``rng.normal(0, σ, 3)`` of
  ``plant.measure``), so both paths see identical noise.

- cabinet (``cabinet.Cabinet``, without injected faults): DAC saturation/quantization, and the trips that change
  the physics (fatal following error, soft limit, non-finite command → amplifiers off, coasting or braking); the
  events and status are then produced by the reference Cabinet itself (:func:`replay_cabinet`).

**Equal bit for bit, not to rounding.** With the 100 nm grating the loop is blind below one LSB, and the
platform's open-loop B mode amplifies any last-bit difference (×15 every 0.2 s in the default experiment) until
an encoder reading rounds the other way, ≈ 1.6 s in: a port that agreed only to 1e-16 flipped 0.7 % of the
counts of a 2.5 s run and moved SC–DC's MAE by 5e-4. So every expression keeps the reference's operand order,
and where numpy does not compute an operation itself the same arithmetic is reproduced:

- 3×3 products: OpenBLAS's FMA chains (``A @ v`` of a C-contiguous A is dgemv_t, ``Aᵀ @ v`` dgemv_n, ``Aᵀ @ B``
  dgemm — the orders differ, see :func:`_gemv_c`, :func:`_gemv_tn`, :func:`_gemm_tn`);
- ``np.linalg.solve``: OpenBLAS's dgesv for n = 3 (getf2 + getrs, :func:`_solve3`);
- ``np.tanh`` and ``np.arcsin`` (numpy's own SIMD code, not libm's): numpy's inner loops themselves, called by
  address through the NEP 43 hooks (:func:`numpy_loops`); sin and cos are libm's in both;
- a numpy scalar's ``c ** 2`` (eq. 13): libm's pow, which is not always c·c.

:func:`exactness_report` checks each of these against numpy on this machine, and ``tests/test_fast_engine.py``
compares whole runs (arrays, events, status) for every law, plant option and cabinet trip.

The compiled functions use ``cache=True`` (compiled once per installed source, ~10 s, then loaded from
``__pycache__``; the numpy-loop and pow addresses are arguments, so the cached code holds no process address)
and ``nogil=True`` (:mod:`.batch` runs configurations on threads). All numba code is in this one file: numba's
cache tracks only the file of a compiled function.
"""
from __future__ import annotations

import ctypes
import ctypes.util

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from .. import plant as pl
from ..config import RunConfig, build_controller
from ..control import compensation as comp
from ..control import errors as err
from ..control.controller import Reference
from ..control import feedback as fb
from ..tapmp import kinematics as kin
from ..tapmp.dynamics import MODELS, TapmpParams

SQRT3 = 1.7320508075688772          # np.sqrt(3.0), as tapmp.kinematics (asserted below)
S3 = SQRT3 / 3.0
assert SQRT3 == kin.SQRT3 and S3 == kin.S3
TANH_SATURATED = 22.0               # numpy's tanh is exactly ±1 from |x| ≥ 18.99 on (exactness_report)

# --- parameter layout: one float64 vector F and one int64 vector I per configuration -------------------------
# plant body (true), then the controller's model body: mp, m1, m2, m3, Iy, L1, g, L1 ** 2 (Python's pow)
F_BODY, F_MODEL = 0, 8
F_TS = 16               # servo period Ts [s]
F_TS2 = 17              # Ts ** 2 (Python's pow, as BackwardDifference)
F_VISC = 18             # 3: viscous c_v
F_COUL = 21             # 3: Coulomb F_c
F_VS = 24               # v_s
F_FLIM = 25             # 3: amplifier limit
F_KAPPA = 28            # κ
F_LSB = 29              # encoder LSB
F_CLIM = 30             # 3: command limit
F_G1 = 33               # 3: kp (PD) or Λp (SC)
F_G2 = 36               # 3: kd (PD) or Λv (SC)
F_D = 39                # 3: D (SC)
F_B = 42                # 3: b of the coupling integral
F_S = 45                # 9: S = I + diag(β) T (cross-coupled), row-major
F_KT = 54               # 3: K_T of the dynamics compensation
F_MBAR = 57             # 3: M̄ of TDE
F_FWARN = 60            # 3: cabinet following-error warning level (marks the ticks to replay)
F_FFATAL = 63           # 3: following-error fatal level
F_SMIN = 66             # 3: soft limits
F_SMAX = 69             # 3
F_BRAKE = 72            # 3: brake damping while the amplifiers are off
F_DAC_FS = 75           # DAC full scale
F_DAC_LSB = 76          # full_scale / 2 ** (bits − 1)
F_DAC_LO = 77           # −2 ** (bits − 1)
F_DAC_HI = 78           # 2 ** (bits − 1) − 1
F_SIZE = 79

UF_TANH, UF_ARCSIN = 0, 1   # rows of the numpy-loop table

I_PLANT_MODEL = 0       # 1 = 'exact', 0 = 'eq13'
I_SUBSTEPS = 1
I_DELAY = 2
I_COULOMB = 3           # any(coulomb) — the reference skips tanh when all are zero
I_NOISE = 4
I_QUANT = 5
I_SHAPER = 6            # SHAPER_*
I_FEEDBACK = 7          # FB_*
I_COMP = 8              # COMP_*
I_CTRL_MODEL = 9        # 1 = 'exact', 0 = 'eq13'
I_TICKS = 10
I_DAC = 11              # 0: no DAC, 1: saturation only, 2: saturation + quantization (cabinet.dac)
I_BRAKE = 12            # 1: dynamic braking when disabled ('brake'), 0: coast
I_SIZE = 13

# status output of simulate: the tick the amplifiers were disabled (−1: never) and why
TRIP_NONE, TRIP_FATAL, TRIP_SOFT, TRIP_INVALID = 0, 1, 2, 3
TRIP_REASONS = {TRIP_FATAL: 'fatal_following_error', TRIP_SOFT: 'soft_limit', TRIP_INVALID: 'invalid_command'}

SHAPER_TRACKING, SHAPER_CROSS, SHAPER_COUPLING = 0, 1, 2
FB_PD, FB_SYNC = 0, 1
COMP_NONE, COMP_DYNAMICS, COMP_TDE = 0, 1, 2


class UnsupportedConfig(ValueError):
    """A configuration the fast engine does not cover (use ``engine='numpy'``)."""


# --- packing (plain Python/numpy) ------------------------------------------------------------------------------

def _body(p: TapmpParams) -> list[float]:
    return [p.mp, p.m1, p.m2, p.m3, p.Iy, p.L1, p.g, p.L1 ** 2]


def _model_flag(model: str, where: str) -> int:
    if model not in MODELS:
        raise UnsupportedConfig(f'{where}: unknown dynamics model {model!r}')
    return 1 if model == 'exact' else 0


def check_supported(cfg: RunConfig) -> None:
    """Refuse clearly what this engine does not implement: any platform but the TAPMP, injected faults."""
    p = cfg.plant.params
    platform = getattr(p, 'platform', 'tapmp')
    if platform != 'tapmp' or type(p) is not pl.PlantParams or not isinstance(p.body, TapmpParams):
        raise UnsupportedConfig(f"the numba engine covers the TAPMP only, not platform {platform!r} "
                                f"({type(p).__name__}); run this configuration with engine='numpy'")
    faults = getattr(cfg.plant, 'safety', None) and cfg.plant.safety.faults
    if faults:
        raise UnsupportedConfig(f"the numba engine does not inject cabinet faults ({[f.name for f in faults]}); "
                                "run this configuration with engine='numpy'")


def pack(cfg: RunConfig) -> tuple[np.ndarray, np.ndarray]:
    """(F, I) parameter vectors of one configuration, read from the same objects the reference path uses."""
    check_supported(cfg)
    p = cfg.plant.params
    F = np.zeros(F_SIZE)
    I = np.zeros(I_SIZE, dtype=np.int64)
    F[F_BODY:F_BODY + 8] = _body(p.body)
    F[F_TS] = p.servo_period
    F[F_TS2] = p.servo_period ** 2
    F[F_VISC:F_VISC + 3] = p.viscous
    F[F_COUL:F_COUL + 3] = p.coulomb
    F[F_VS] = p.coulomb_velocity
    F[F_FLIM:F_FLIM + 3] = p.force_limit
    F[F_KAPPA] = p.force_per_command_unit
    F[F_LSB] = p.encoder_lsb
    I[I_PLANT_MODEL] = _model_flag(p.model, 'plant.model')
    I[I_SUBSTEPS] = p.substeps
    I[I_DELAY] = p.command_delay
    I[I_COULOMB] = int(any(p.coulomb))
    I[I_NOISE] = int(p.noise_std > 0.0)
    I[I_QUANT] = int(p.encoder_lsb > 0.0)
    I[I_TICKS] = cfg.plant.ticks
    if p.substeps < 1 or p.command_delay < 0:
        raise UnsupportedConfig('substeps ≥ 1 and command_delay ≥ 0 required')
    sp = cfg.plant.safety                  # cabinet.Cabinet: the checks that change the physics, and the DAC
    F[F_FWARN:F_FWARN + 3] = sp.following_warning
    F[F_FFATAL:F_FFATAL + 3] = sp.following_fatal
    F[F_SMIN:F_SMIN + 3] = sp.soft_min
    F[F_SMAX:F_SMAX + 3] = sp.soft_max
    F[F_BRAKE:F_BRAKE + 3] = sp.brake_damping
    I[I_BRAKE] = int(sp.disabled == 'brake')
    if sp.dac_bits or np.isfinite(sp.dac_full_scale):
        F[F_DAC_FS] = sp.dac_full_scale
        I[I_DAC] = 1
        if sp.dac_bits > 0 and np.isfinite(sp.dac_full_scale):
            I[I_DAC] = 2
            F[F_DAC_LSB] = sp.dac_full_scale / 2 ** (sp.dac_bits - 1)
            F[F_DAC_LO], F[F_DAC_HI] = -2 ** (sp.dac_bits - 1), 2 ** (sp.dac_bits - 1) - 1

    _pack_law(build_controller(cfg.controller), F, I)
    return F, I


def _pack_law(ctrl, F: np.ndarray, I: np.ndarray) -> None:
    """The controller's slots of (F, I), read from the reference composition ``ctrl`` (``config.build_controller``):
    its parts are read, never re-derived."""
    F[F_CLIM:F_CLIM + 3] = np.broadcast_to(ctrl.command_limit, (3,))
    s, f, c = ctrl.shaper, ctrl.feedback, ctrl.compensation
    if type(s) is err.TrackingError:
        I[I_SHAPER] = SHAPER_TRACKING
    elif type(s) is err.CrossCoupledError:
        I[I_SHAPER] = SHAPER_CROSS
        F[F_S:F_S + 9] = np.asarray(s.S, dtype=float).reshape(9)
    elif type(s) is err.CouplingIntegralError:
        I[I_SHAPER] = SHAPER_COUPLING
        F[F_B:F_B + 3] = s.b
    else:
        raise UnsupportedConfig(f'error shaping {type(s).__name__} is not in the fast engine')
    if type(f) is fb.PDFeedback:
        I[I_FEEDBACK] = FB_PD
        F[F_G1:F_G1 + 3], F[F_G2:F_G2 + 3] = f.kp, f.kd
    elif type(f) is fb.SyncFeedback:
        I[I_FEEDBACK] = FB_SYNC
        F[F_G1:F_G1 + 3], F[F_G2:F_G2 + 3], F[F_D:F_D + 3] = f.lambda_p, f.lambda_v, f.D
    else:
        raise UnsupportedConfig(f'feedback {type(f).__name__} is not in the fast engine')
    if type(c) is comp.NoCompensation:
        I[I_COMP] = COMP_NONE
    elif type(c) is comp.TapmpDynamicsCompensation:
        I[I_COMP] = COMP_DYNAMICS
        F[F_KT:F_KT + 3] = np.broadcast_to(c.K_T, (3,))
        F[F_MODEL:F_MODEL + 8] = _body(c.params)
        I[I_CTRL_MODEL] = _model_flag(c.model, 'controller.model_form')
    elif type(c) is comp.TimeDelayEstimation:
        I[I_COMP] = COMP_TDE
        F[F_MBAR:F_MBAR + 3] = np.broadcast_to(c.M_bar, (3,))
    else:
        raise UnsupportedConfig(f'compensation {type(c).__name__} is not in the fast engine')


def draw_noise(cfg: RunConfig) -> np.ndarray:
    """The encoder noise of every tick, (N, 3): the draws ``plant.measure`` makes, in the same order."""
    p = cfg.plant.params
    if p.noise_std > 0.0:
        return np.random.default_rng(cfg.plant.seed).normal(0.0, p.noise_std, (cfg.plant.ticks, 3))
    return np.zeros((0, 3))


def reference_views(ref: dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
    """q, q̇, q̈, x, ẋ, ẍ of ``runner.reference_arrays`` as C-contiguous (N, 3) float arrays (no copy if they are)."""
    return tuple(np.ascontiguousarray(ref[key], dtype=np.float64) for key in ('q', 'qd', 'qdd', 'x', 'xd', 'xdd'))


def start_vector(cfg: RunConfig) -> np.ndarray:
    from ..runner import start_state
    s = start_state(cfg.plant)
    return np.concatenate([s.x, s.xd]).astype(float)


# --- exact primitives -----------------------------------------------------------------------------------------
# numpy hands 3×3 products to OpenBLAS (SkylakeX/Haswell kernels: FMA chains), np.linalg.solve to OpenBLAS's
# getf2/getrs, np.tanh/np.arcsin to its own SIMD loops, and a numpy scalar's ``c ** 2`` to libm's pow. Each is
# reproduced here operation for operation (measured against numpy by :func:`exactness_report`, asserted by the
# tests): FMA chains in BLAS order, the LU sequence below, and the very loops numpy calls, by address.

@intrinsic
def _fma(typingctx, a, b, c):
    """fma(a, b, c) = a·b + c with one rounding (llvm.fma → vfmadd)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic('llvm.fma', [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)
    return sig, codegen


@intrinsic
def _call_strided_loop(typingctx, fn, ctx, data, dims, strides, aux):
    """Call a numpy ``PyArrayMethod_StridedLoop`` given as addresses (runtime values, so the cache stays valid)."""
    sig = types.int32(types.intp, types.intp, types.intp, types.intp, types.intp, types.intp)

    def codegen(context, builder, signature, args):
        i8p = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.IntType(32), [i8p] * 5)
        f = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(f, [builder.inttoptr(a, i8p) for a in args[1:]])
    return sig, codegen


@intrinsic
def _call_d_dd(typingctx, fn, x, y):
    """Call a C ``double f(double, double)`` given by address (libm's pow: opaque, so never rewritten to x·x)."""
    sig = types.float64(types.intp, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        f = builder.inttoptr(args[0], ir.FunctionType(d, [d, d]).as_pointer())
        return builder.call(f, [args[1], args[2]])
    return sig, codegen


@njit(cache=True, inline='always')
def _gemv_c(A, v0, v1, v2):
    """A @ v for a C-contiguous 3×3 A (BLAS dgemv_t): ((a_i1 v1) ⊕ a_i0 v0) ⊕ a_i2 v2, fused."""
    return (_fma(A[2], v2, _fma(A[0], v0, A[1] * v1)),
            _fma(A[5], v2, _fma(A[3], v0, A[4] * v1)),
            _fma(A[8], v2, _fma(A[6], v0, A[7] * v1)))


@njit(cache=True, inline='always')
def _gemv_tn(A, v0, v1, v2):
    """Aᵀ @ v for a C-contiguous A, i.e. an F-contiguous operand (BLAS dgemv_n): FMA chain j = 0, 1, 2."""
    return (_fma(A[6], v2, _fma(A[3], v1, A[0] * v0)),
            _fma(A[7], v2, _fma(A[4], v1, A[1] * v0)),
            _fma(A[8], v2, _fma(A[5], v1, A[2] * v0)))


@njit(cache=True, inline='always')
def _gemm_tn(A, B):
    """Aᵀ @ B, 3×3 (BLAS dgemm): out_ij = FMA chain over k = 0, 1, 2 of A_ki B_kj."""
    return (_fma(A[6], B[6], _fma(A[3], B[3], A[0] * B[0])),
            _fma(A[6], B[7], _fma(A[3], B[4], A[0] * B[1])),
            _fma(A[6], B[8], _fma(A[3], B[5], A[0] * B[2])),
            _fma(A[7], B[6], _fma(A[4], B[3], A[1] * B[0])),
            _fma(A[7], B[7], _fma(A[4], B[4], A[1] * B[1])),
            _fma(A[7], B[8], _fma(A[4], B[5], A[1] * B[2])),
            _fma(A[8], B[6], _fma(A[5], B[3], A[2] * B[0])),
            _fma(A[8], B[7], _fma(A[5], B[4], A[2] * B[1])),
            _fma(A[8], B[8], _fma(A[5], B[5], A[2] * B[2])))


@njit(cache=True, inline='always')
def _solve3(A, b0, b1, b2):
    """np.linalg.solve(A, b) for a 3×3 A (row-major tuple) as OpenBLAS's dgesv computes it.

    getf2 (left-looking LU, partial pivoting on the first largest |a|, multipliers scaled by the reciprocal of
    the pivot; column 1 updated by an unfused product, column 2 by a dot then a fused gemv sum), then getrs:
    row swaps, unit-lower and upper triangular solves with fused axpy updates.
    """
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = A
    # column 0: pivot and multipliers
    p = 0
    m = abs(a00)
    if abs(a10) > m:
        p = 1
        m = abs(a10)
    if abs(a20) > m:
        p = 2
    if p == 1:
        a00, a01, a02, a10, a11, a12 = a10, a11, a12, a00, a01, a02
        b0, b1 = b1, b0
    elif p == 2:
        a00, a01, a02, a20, a21, a22 = a20, a21, a22, a00, a01, a02
        b0, b2 = b2, b0
    t = 1.0 / a00
    l10 = a10 * t
    l20 = a20 * t
    # column 1
    a11 = a11 - l10 * a01
    a21 = a21 - l20 * a01
    if abs(a21) > abs(a11):
        l10, l20 = l20, l10
        a11, a21 = a21, a11
        a12, a22 = a22, a12
        b1, b2 = b2, b1
    l21 = a21 * (1.0 / a11)
    # column 2
    a12 = a12 - l10 * a02
    a22 = a22 - _fma(l21, a12, l20 * a02)
    # L y = P b, then U x = y
    b1 = _fma(-b0, l10, b1)
    b2 = _fma(-b0, l20, b2)
    b2 = _fma(-b1, l21, b2)
    x2 = b2 / a22
    b0 = _fma(-x2, a02, b0)
    b1 = _fma(-x2, a12, b1)
    x1 = b1 / a11
    b0 = _fma(-x1, a01, b0)
    x0 = b0 / a00
    return x0, x1, x2


@njit(cache=True, inline='always')
def _ufunc(L, row, hd, n):
    """numpy's own loop ``L[row]`` = (loop, context, auxdata) on io[0:n] → io[4:4 + n].

    ``hd`` = [&io[0], &io[4], 3, 1, 8, 8]: the data pointers, the length (3 or 1) and the strides.
    """
    a = hd.ctypes.data
    return _call_strided_loop(L[row, 0], L[row, 1], a, a + (16 if n == 3 else 24), a + 32, L[row, 2])


@njit(cache=True, inline='always')
def _tanh3(x0, x1, x2, L, io, hd):
    """np.tanh of a 3-vector. numpy's loop returns exactly ±1 for |x| ≥ 18.99 (checked by exactness_report),
    so the call is made only when some |x| < TANH_SATURATED (near a velocity reversal)."""
    if abs(x0) >= TANH_SATURATED and abs(x1) >= TANH_SATURATED and abs(x2) >= TANH_SATURATED:
        return np.sign(x0), np.sign(x1), np.sign(x2)
    io[0] = x0
    io[1] = x1
    io[2] = x2
    _ufunc(L, UF_TANH, hd, 3)
    return io[4], io[5], io[6]


@njit(cache=True, inline='always')
def _arcsin(x, L, io, hd):
    io[0] = x
    _ufunc(L, UF_ARCSIN, hd, 1)
    return io[4]


@njit(cache=True, inline='always')
def _jac(c, s, L1):
    """J(x) of eq. 4, row-major, with the numbers kin.jacobian puts in it."""
    return (1.0, S3, L1 * (S3 * c + s), 1.0, 0.0, 0.0, 1.0, -S3, L1 * (S3 * c - s))


@njit(cache=True, inline='always')
def _mass_coriolis(c, s, Bd, P, o, exact, powfn):
    """M(x) (row-major) and the third column of C(x, ẋ) (its other columns are zero in both forms).

    ``exact`` (dynamics.inertia/coriolis, model 'exact'): M = diag(mp, mp, Iy) + Jᵀ (m ⊙ J), C = Jᵀ (m ⊙ J̇) with
    J̇'s only column (L1 Ḃ (c − (√3/3) s), 0, −L1 Ḃ (c + (√3/3) s)) (eq. 4, 12–13); otherwise eq. 13 as printed,
    whose squares are numpy-scalar ``** 2``, i.e. libm pow.
    """
    mp, m1, m2, m3, Iy, L1, L1sq = P[o], P[o + 1], P[o + 2], P[o + 3], P[o + 4], P[o + 5], P[o + 7]
    if exact:
        J = _jac(c, s, L1)
        W = (m1 * J[0], m1 * J[1], m1 * J[2], m2 * J[3], m2 * J[4], m2 * J[5], m3 * J[6], m3 * J[7], m3 * J[8])
        X = _gemm_tn(J, W)
        M = (mp + X[0], 0.0 + X[1], 0.0 + X[2], 0.0 + X[3], mp + X[4], 0.0 + X[5], 0.0 + X[6], 0.0 + X[7],
             Iy + X[8])
        da = L1 * Bd * (c - S3 * s)
        db = -L1 * Bd * (c + S3 * s)
        # C = Jᵀ V with V = m ⊙ J̇ = [[0, 0, m1 da], [0, 0, m2·0], [0, 0, m3 db]]: its third column, the same FMA
        # chain as _gemm_tn (the other two columns are sums of zero products and never used)
        V2, V5, V8 = m1 * da, m2 * 0.0, m3 * db
        return (M, _fma(J[6], V8, _fma(J[3], V5, J[0] * V2)), _fma(J[7], V8, _fma(J[4], V5, J[1] * V2)),
                _fma(J[8], V8, _fma(J[5], V5, J[2] * V2)))
    k = 2.0 * SQRT3 * m1 * L1 / 3.0
    c2 = _call_d_dd(powfn, c, 2.0)
    s2 = _call_d_dd(powfn, s, 2.0)
    M = (mp + m1 + m2 + m3, 0.0, k * c,
         0.0, mp + 2.0 * m1 / 3.0, k * s,
         k * c, k * s, Iy + 2.0 * m1 * (L1sq * c2 / 3.0 + L1sq * s2))
    kd = 2.0 * SQRT3 * m1 * L1 * Bd / 3.0
    return M, -kd * s, kd * c, 4.0 * m1 * L1sq * Bd * c * s / 3.0


@njit(cache=True, inline='always')
def _cx(C2, v0, v1, v2):
    """C @ v with C zero but in its third column (BLAS dgemv_t: the zero terms are exact zeros)."""
    return _fma(C2, v2, _fma(0.0, v0, 0.0 * v1))


@njit(cache=True, inline='always')
def _plant_accel(s, c, v0, v1, v2, f0, f1, f2, P, exact, coulomb, brake, L, io, hd, powfn):
    """ẍ of the plant under motor forces f: plant.derivative + dynamics.accel, ẍ = M⁻¹ (Jᵀ(f + f_fr) − C ẋ − G);
    ``s``, ``c`` = sin B, cos B; ``brake``: the amplifiers are off and short the windings, f_fr gets −c_brake q̇."""
    J = _jac(c, s, P[F_BODY + 5])
    qd0, qd1, qd2 = _gemv_c(J, v0, v1, v2)                          # q̇ = J ẋ
    r0 = -P[F_VISC] * qd0                                           # −c_v q̇ − F_c tanh(q̇ / v_s)
    r1 = -P[F_VISC + 1] * qd1
    r2 = -P[F_VISC + 2] * qd2
    if coulomb:
        vs = P[F_VS]
        t0, t1, t2 = _tanh3(qd0 / vs, qd1 / vs, qd2 / vs, L, io, hd)
        r0 = r0 - P[F_COUL] * t0
        r1 = r1 - P[F_COUL + 1] * t1
        r2 = r2 - P[F_COUL + 2] * t2
    g0, g1, g2 = f0 + r0, f1 + r1, f2 + r2
    if brake:
        g0 = g0 - P[F_BRAKE] * qd0
        g1 = g1 - P[F_BRAKE + 1] * qd1
        g2 = g2 - P[F_BRAKE + 2] * qd2
    u0, u1, u2 = _gemv_tn(J, g0, g1, g2)                            # u = Jᵀ (f + f_fr)
    M, C02, C12, C22 = _mass_coriolis(c, s, v2, P, F_BODY, exact, powfn)
    return _solve3(M, u0 - _cx(C02, v0, v1, v2) - 0.0,
                   u1 - _cx(C12, v0, v1, v2) - P[F_BODY] * P[F_BODY + 6],
                   u2 - _cx(C22, v0, v1, v2) - 0.0)


@njit(cache=True, inline='always')
def _dynamics_compensation(q0, q1, q2, qd0, qd1, qd2, xdr0, xdr1, xdr2, xddr0, xddr1, xddr2, P, exact, L, io,
                           hd, powfn):
    """u_d = J⁻ᵀ(x) (M(x) ẍ_d + C(x, ẋ) ẋ_d + G), x = FK(q) (eq. 1), ẋ = J⁻¹(x) q̇ (compensation + feedforward)."""
    L1 = P[F_MODEL + 5]
    B = -_arcsin(SQRT3 * (2.0 * q1 - q0 - q2) / (2.0 * L1), L, io, hd)
    c = np.cos(B)
    s = np.sin(B)
    J = _jac(c, s, L1)
    xd0, xd1, xd2 = _solve3(J, qd0, qd1, qd2)
    M, C02, C12, C22 = _mass_coriolis(c, s, xd2, P, F_MODEL, exact, powfn)
    m0, m1, m2 = _gemv_c(M, xddr0, xddr1, xddr2)
    u0 = m0 + _cx(C02, xdr0, xdr1, xdr2) + 0.0
    u1 = m1 + _cx(C12, xdr0, xdr1, xdr2) + P[F_MODEL] * P[F_MODEL + 6]
    u2 = m2 + _cx(C22, xdr0, xdr1, xdr2) + 0.0
    JT = (J[0], J[3], J[6], J[1], J[4], J[7], J[2], J[5], J[8])
    return _solve3(JT, u0, u1, u2)


@njit(cache=True, inline='always')
def _rk4_period(x0, x1, x2, v0, v1, v2, f0, f1, f2, s, c, measured, P, pexact, coulomb, braking, L, io, hd, powfn,
                substeps, h, hh, h6):
    """integrators.rk4 over one servo period on y = (x, ẋ) under constant motor forces; ẍ depends on x through B
    only. Stage j evaluates f at y + c_j h k_(j−1) (c = 0, ½, ½, 1) and adds w_j k_j (w = 1, 2, 2, 1) in the order
    of (h / 6)(k1 + 2 k2 + 2 k3 + k4). ``measured``: (s, c) are already sin/cos of the pose (first stage)."""
    for sub in range(substeps):
        yB, w0, w1, w2 = x2, v0, v1, v2
        for j in range(4):
            if j > 0 or sub > 0 or not measured:
                s = np.sin(yB)
                c = np.cos(yB)
            a0, a1, a2 = _plant_accel(s, c, w0, w1, w2, f0, f1, f2, P, pexact, coulomb, braking, L, io, hd, powfn)
            if j == 0:
                sx0, sx1, sx2, sv0, sv1, sv2 = w0, w1, w2, a0, a1, a2
            elif j < 3:
                sx0, sx1, sx2 = sx0 + 2.0 * w0, sx1 + 2.0 * w1, sx2 + 2.0 * w2
                sv0, sv1, sv2 = sv0 + 2.0 * a0, sv1 + 2.0 * a1, sv2 + 2.0 * a2
            else:
                sx0, sx1, sx2 = sx0 + w0, sx1 + w1, sx2 + w2
                sv0, sv1, sv2 = sv0 + a0, sv1 + a1, sv2 + a2
            cj = h if j == 2 else hh
            yB = x2 + cj * w2
            w0, w1, w2 = v0 + cj * a0, v1 + cj * a1, v2 + cj * a2
        x0 = x0 + h6 * sx0
        x1 = x1 + h6 * sx1
        x2 = x2 + h6 * sx2
        v0 = v0 + h6 * sv0
        v1 = v1 + h6 * sv1
        v2 = v2 + h6 * sv2
    return x0, x1, x2, v0, v1, v2


@njit(cache=True, inline='always')
def _law(P, I, q0, q1, q2, qd0, qd1, qd2, qdd0, qdd1, qdd2, rq, rqd, rqdd, rxd, rxdd, i0, i1, i2, up0, up1, up2, dt,
         L, io, hd, powfn):
    """``Controller.step`` after the backward differences, shared by :func:`simulate` and
    :func:`controller_step`: the reference rows of the tick, ∫c dt (``i*``) and the previous command (``up*``) in;
    the clipped command and the new ∫c dt out."""
    # e = q_d − q, ė = q̇_d − q̇ and the deviation c (eq. 15, 18, 21; errors.py)
    e0 = rq[0] - q0
    e1 = rq[1] - q1
    e2 = rq[2] - q2
    ed0 = rqd[0] - qd0
    ed1 = rqd[1] - qd1
    ed2 = rqd[2] - qd2
    es0 = e0 - e1
    es1 = e1 - e2
    es2 = e2 - e0
    c0 = es0 - es2
    c1 = es1 - es0
    c2 = es2 - es1
    shaper = I[I_SHAPER]
    if shaper == SHAPER_COUPLING:      # e_c = e + B ∫c, ė_c = ė + B c (eq. 20–23)
        i0 = i0 + c0 * dt
        i1 = i1 + c1 * dt
        i2 = i2 + c2 * dt
        E0 = e0 + P[F_B] * i0
        E1 = e1 + P[F_B + 1] * i1
        E2 = e2 + P[F_B + 2] * i2
        Ed0 = ed0 + P[F_B] * c0
        Ed1 = ed1 + P[F_B + 1] * c1
        Ed2 = ed2 + P[F_B + 2] * c2
    elif shaper == SHAPER_CROSS:       # E = (I + βT) e, Ė = (I + βT) ė (001 eq. 13–15)
        S = (P[F_S], P[F_S + 1], P[F_S + 2], P[F_S + 3], P[F_S + 4], P[F_S + 5], P[F_S + 6], P[F_S + 7],
             P[F_S + 8])
        E0, E1, E2 = _gemv_c(S, e0, e1, e2)
        Ed0, Ed1, Ed2 = _gemv_c(S, ed0, ed1, ed2)
    else:
        E0, E1, E2, Ed0, Ed1, Ed2 = e0, e1, e2, ed0, ed1, ed2
    if I[I_FEEDBACK] == FB_SYNC:       # Λv (ė_c + D e_c) + Λp c (eq. 24–25)
        w0 = P[F_G2] * (Ed0 + P[F_D] * E0) + P[F_G1] * c0
        w1 = P[F_G2 + 1] * (Ed1 + P[F_D + 1] * E1) + P[F_G1 + 1] * c1
        w2 = P[F_G2 + 2] * (Ed2 + P[F_D + 2] * E2) + P[F_G1 + 2] * c2
    else:                              # kp E + kd Ė
        w0 = P[F_G1] * E0 + P[F_G2] * Ed0
        w1 = P[F_G1 + 1] * E1 + P[F_G2 + 1] * Ed1
        w2 = P[F_G1 + 2] * E2 + P[F_G2 + 2] * Ed2
    compensation = I[I_COMP]
    if compensation == COMP_DYNAMICS:  # K_T u_d (eq. 25–26, 39)
        ud0, ud1, ud2 = _dynamics_compensation(q0, q1, q2, qd0, qd1, qd2, rxd[0], rxd[1], rxd[2],
                                               rxdd[0], rxdd[1], rxdd[2], P, I[I_CTRL_MODEL] == 1, L, io, hd,
                                               powfn)
        w0 = w0 + P[F_KT] * ud0
        w1 = w1 + P[F_KT + 1] * ud1
        w2 = w2 + P[F_KT + 2] * ud2
    elif compensation == COMP_TDE:     # M̄ q̈_d + τ_(t−L) − M̄ q̈_(t−L) (001 eq. 19, 22)
        w0 = w0 + (P[F_MBAR] * rqdd[0] + up0 - P[F_MBAR] * qdd0)
        w1 = w1 + (P[F_MBAR + 1] * rqdd[1] + up1 - P[F_MBAR + 1] * qdd1)
        w2 = w2 + (P[F_MBAR + 2] * rqdd[2] + up2 - P[F_MBAR + 2] * qdd2)
    else:
        w0 = w0 + 0.0
        w1 = w1 + 0.0
        w2 = w2 + 0.0
    # np.clip(u, −limit, limit)
    return (min(max(w0, -P[F_CLIM]), P[F_CLIM]), min(max(w1, -P[F_CLIM + 1]), P[F_CLIM + 1]),
            min(max(w2, -P[F_CLIM + 2]), P[F_CLIM + 2]), i0, i1, i2)


@njit(cache=True, nogil=True)
def simulate(P, I, rq, rqd, rqdd, rx, rxd, rxdd, noise, y0, L, powfn, q_meas, command, applied, x_true, hit,
             status, max_fe):
    """The runner's loop (runner.run) for ticks 0 … N−1: record x, measure, cabinet read, controller step,
    cabinet drive, plant transition.

    ``rq`` … ``rxdd`` are :func:`reference_views`, ``noise`` :func:`draw_noise`, ``y0`` = (x, ẋ) at t = 0, ``L``
    and ``powfn`` the addresses of :func:`numpy_loops` and libm's pow. Filled in place: the four (N, 3) outputs;
    ``hit[k]`` = 1 where a cabinet check fires (warning, fatal, soft limit, non-finite command: the ticks
    :func:`replay_cabinet` hands the Cabinet); ``status`` = (tick the amplifiers were disabled or −1, TRIP_*);
    ``max_fe`` = the maximum |q_d − q| per motor (np.maximum's NaN rule).
    """
    io = np.zeros(8)                     # numpy's loops read io[0:3] and write io[4:7]
    hd = np.empty(6, dtype=np.int64)
    hd[0] = io.ctypes.data
    hd[1] = io.ctypes.data + 32
    hd[2] = 3
    hd[3] = 1
    hd[4] = 8
    hd[5] = 8
    N = I[I_TICKS]
    Ts = P[F_TS]
    dt2 = P[F_TS2]
    substeps = I[I_SUBSTEPS]
    h = Ts / substeps
    hh = 0.5 * h
    h6 = h / 6.0
    delay = I[I_DELAY]
    pexact = I[I_PLANT_MODEL] == 1
    coulomb = I[I_COULOMB] == 1
    has_noise = I[I_NOISE] == 1
    quant = I[I_QUANT] == 1
    L1p = P[F_BODY + 5]
    lsb = P[F_LSB]
    kappa = P[F_KAPPA]
    dac = I[I_DAC]
    brake = I[I_BRAKE] == 1
    drive = np.zeros((N, 3))            # what the cabinet hands the plant each tick (its delay queue)
    enabled = True
    braking = False
    status[0] = -1
    status[1] = TRIP_NONE
    lc0 = lc1 = lc2 = 0.0               # the cabinet's last valid command

    x0, x1, x2, v0, v1, v2 = y0[0], y0[1], y0[2], y0[3], y0[4], y0[5]
    p0 = p1 = p2 = 0.0          # q_(k−1)
    pp0 = pp1 = pp2 = 0.0       # q_(k−2)
    i0 = i1 = i2 = 0.0          # ∫ c dt
    u0p = u1p = u2p = 0.0       # previous (clipped) command
    for k in range(N):
        x_true[k, 0] = x0
        x_true[k, 1] = x1
        x_true[k, 2] = x2
        # --- measure (plant.measure): q = IK(x) (eq. 2), + noise, quantized to the LSB
        c = np.cos(x2)
        s = np.sin(x2)
        q0 = x0 + S3 * x1 + L1p * (1.0 - c + S3 * s)
        q1 = x0
        q2 = x0 - S3 * x1 - L1p * (1.0 - c - S3 * s)
        if has_noise:
            q0 = q0 + noise[k, 0]
            q1 = q1 + noise[k, 1]
            q2 = q2 + noise[k, 2]
        if quant:
            q0 = lsb * np.rint(q0 / lsb)
            q1 = lsb * np.rint(q1 / lsb)
            q2 = lsb * np.rint(q2 / lsb)
        q_meas[k, 0] = q0
        q_meas[k, 1] = q1
        q_meas[k, 2] = q2
        # --- cabinet.read / check_limits: a fatal following error or a soft-limit violation disables
        fire = False
        fatal = False
        soft = False
        for i in range(3):
            fe = abs(rq[k, i] - q_meas[k, i])
            if max_fe[i] == max_fe[i] and not fe <= max_fe[i]:
                max_fe[i] = fe
            if fe > P[F_FFATAL + i]:
                fatal = True
            if q_meas[k, i] < P[F_SMIN + i] or q_meas[k, i] > P[F_SMAX + i]:
                soft = True
            if fe > P[F_FWARN + i]:
                fire = True
        if fatal and enabled:
            enabled = False
            status[0] = k
            status[1] = TRIP_FATAL
        if soft and enabled:
            enabled = False
            status[0] = k
            status[1] = TRIP_SOFT
        hit[k] = fire or fatal or soft

        # --- controller (Controller.step): backward differences (BackwardDifference)
        if k >= 1:
            qd0 = (q0 - p0) / Ts
            qd1 = (q1 - p1) / Ts
            qd2 = (q2 - p2) / Ts
        else:
            qd0 = qd1 = qd2 = 0.0
        if k >= 2:
            qdd0 = (q0 - 2.0 * p0 + pp0) / dt2
            qdd1 = (q1 - 2.0 * p1 + pp1) / dt2
            qdd2 = (q2 - 2.0 * p2 + pp2) / dt2
        else:
            qdd0 = qdd1 = qdd2 = 0.0
        pp0, pp1, pp2 = p0, p1, p2
        p0, p1, p2 = q0, q1, q2
        u0p, u1p, u2p, i0, i1, i2 = _law(P, I, q0, q1, q2, qd0, qd1, qd2, qdd0, qdd1, qdd2, rq[k], rqd[k], rqdd[k],
                                         rxd[k], rxdd[k], i0, i1, i2, u0p, u1p, u2p, Ts, L, io, hd, powfn)
        command[k, 0] = u0p
        command[k, 1] = u1p
        command[k, 2] = u2p

        # --- cabinet.drive: a non-finite command is rejected (disables), the last valid one is held; the DAC
        if np.isfinite(u0p) and np.isfinite(u1p) and np.isfinite(u2p):
            lc0, lc1, lc2 = u0p, u1p, u2p
        else:
            hit[k] = True
            if enabled:
                enabled = False
                status[0] = k
                status[1] = TRIP_INVALID
        d0, d1, d2 = lc0, lc1, lc2
        if dac >= 1:
            fs = P[F_DAC_FS]
            d0 = min(max(d0, -fs), fs)
            d1 = min(max(d1, -fs), fs)
            d2 = min(max(d2, -fs), fs)
            if dac == 2:
                lsb_u = P[F_DAC_LSB]
                d0 = min(max(np.rint(d0 / lsb_u), P[F_DAC_LO]), P[F_DAC_HI]) * lsb_u
                d1 = min(max(np.rint(d1 / lsb_u), P[F_DAC_LO]), P[F_DAC_HI]) * lsb_u
                d2 = min(max(np.rint(d2 / lsb_u), P[F_DAC_LO]), P[F_DAC_HI]) * lsb_u
        if not enabled:
            d0 = d1 = d2 = 0.0
            braking = brake
        drive[k, 0] = d0
        drive[k, 1] = d1
        drive[k, 2] = d2

        # --- plant (plant.transition): the drive of tick k − d through the amplifier, held over [t_k, t_(k+1))
        if k >= delay:
            a0 = kappa * drive[k - delay, 0]
            a1 = kappa * drive[k - delay, 1]
            a2 = kappa * drive[k - delay, 2]
        else:
            a0 = a1 = a2 = kappa * 0.0
        f0 = min(max(a0, -P[F_FLIM]), P[F_FLIM])
        f1 = min(max(a1, -P[F_FLIM + 1]), P[F_FLIM + 1])
        f2 = min(max(a2, -P[F_FLIM + 2]), P[F_FLIM + 2])
        if not enabled:                    # Drive(enabled=False).amplifier: no force
            f0 = f1 = f2 = 0.0
        applied[k, 0] = f0
        applied[k, 1] = f1
        applied[k, 2] = f2
        x0, x1, x2, v0, v1, v2 = _rk4_period(x0, x1, x2, v0, v1, v2, f0, f1, f2, s, c, True, P, pexact, coulomb,
                                             braking, L, io, hd, powfn, substeps, h, hh, h6)



# --- one plant period at a time (the plant node's per-tick transition) ---------------------------------------

D_ENABLED, D_EFFICIENCY, D_LOAD, D_BRAKE = 0, 1, 2, 3     # flags of the Drive, in ``drv[12:16]``


@njit(cache=True, nogil=True)
def plant_period(P, I, x, xd, u, drv, L, powfn, io, hd):
    """``plant.transition`` after the delay queue: one servo period from (x, ẋ) under the command ``u`` that is
    applied now. ``drv`` = efficiency (3), load (3), brake damping (3), unused (3), then the flags
    (enabled, efficiency, load, brake) of the Drive (``D_*``; all off but enabled = the plain rig). Returns
    (y = (x, ẋ) after the period, the amplifier output)."""
    Ts = P[F_TS]
    substeps = I[I_SUBSTEPS]
    h = Ts / substeps
    hh = 0.5 * h
    h6 = h / 6.0
    pexact = I[I_PLANT_MODEL] == 1
    coulomb = I[I_COULOMB] == 1
    kappa = P[F_KAPPA]
    enabled = drv[12] != 0.0
    braking = (not enabled) and drv[15] != 0.0
    # motor_force: clip(κ u, ±f_max); Drive.amplifier: zero when disabled, else α f
    f0 = min(max(kappa * u[0], -P[F_FLIM]), P[F_FLIM])
    f1 = min(max(kappa * u[1], -P[F_FLIM + 1]), P[F_FLIM + 1])
    f2 = min(max(kappa * u[2], -P[F_FLIM + 2]), P[F_FLIM + 2])
    if not enabled:
        f0 = f1 = f2 = 0.0
    elif drv[13] != 0.0:
        f0, f1, f2 = drv[0] * f0, drv[1] * f1, drv[2] * f2
    applied = np.empty(3)
    applied[0] = f0
    applied[1] = f1
    applied[2] = f2
    if drv[14] != 0.0:                  # a load is external: in the forces integrated, not in ``applied``
        f0, f1, f2 = f0 + drv[3], f1 + drv[4], f2 + drv[5]
    Pb = P.copy() if braking else P     # the brake damping of this Drive in the slots _plant_accel reads
    if braking:
        Pb[F_BRAKE] = drv[6]
        Pb[F_BRAKE + 1] = drv[7]
        Pb[F_BRAKE + 2] = drv[8]
    x0, x1, x2, v0, v1, v2 = x[0], x[1], x[2], xd[0], xd[1], xd[2]
    x0, x1, x2, v0, v1, v2 = _rk4_period(x0, x1, x2, v0, v1, v2, f0, f1, f2, 0.0, 0.0, False, Pb, pexact, coulomb,
                                         braking, L, io, hd, powfn, substeps, h, hh, h6)
    y = np.empty(6)
    y[0] = x0
    y[1] = x1
    y[2] = x2
    y[3] = v0
    y[4] = v1
    y[5] = v2
    return y, applied


def pack_plant(params) -> tuple[np.ndarray, np.ndarray]:
    """(F, I) of the plant part alone (the slots :func:`plant_period` reads), from ``plant.PlantParams``."""
    platform = getattr(params, 'platform', 'tapmp')
    if platform != 'tapmp' or type(params) is not pl.PlantParams or not isinstance(params.body, TapmpParams):
        raise UnsupportedConfig(f"the numba plant covers the TAPMP only, not platform {platform!r} "
                                f"({type(params).__name__}); use plant.engine: numpy")
    if params.substeps < 1 or params.command_delay < 0:
        raise UnsupportedConfig('substeps ≥ 1 and command_delay ≥ 0 required')
    F = np.zeros(F_SIZE)
    I = np.zeros(I_SIZE, dtype=np.int64)
    F[F_BODY:F_BODY + 8] = _body(params.body)
    F[F_TS] = params.servo_period
    F[F_VISC:F_VISC + 3] = params.viscous
    F[F_COUL:F_COUL + 3] = params.coulomb
    F[F_VS] = params.coulomb_velocity
    F[F_FLIM:F_FLIM + 3] = params.force_limit
    F[F_KAPPA] = params.force_per_command_unit
    I[I_PLANT_MODEL] = _model_flag(params.model, 'plant.model')
    I[I_SUBSTEPS] = params.substeps
    I[I_COULOMB] = int(any(params.coulomb))
    return F, I


class Stepper:
    """``plant.transition(state, command, params, drive)`` for the TAPMP, compiled: the same PlantState, bit for
    bit, in a few µs (the delay queue is kept in Python, the period in :func:`plant_period`)."""

    def __init__(self, params) -> None:
        self.params = params
        self.F, self.I = pack_plant(params)
        self.L, self.powfn = numpy_loops(), libm_pow()
        self.io = np.zeros(8)
        hd = np.empty(6, dtype=np.int64)
        hd[:] = (self.io.ctypes.data, self.io.ctypes.data + 32, 3, 1, 8, 8)
        self.hd = hd
        self.plain = np.zeros(16)
        self.plain[12] = 1.0
        self.drv = np.zeros(16)
        self(pl.initial_state(params, np.zeros(3)), np.zeros(3))     # compile (or load the cache) now

    def _drive(self, drive: pl.Drive | None) -> np.ndarray:
        if drive is None:
            return self.plain
        d = self.drv
        d[:] = 0.0
        if drive.enabled:
            d[12] = 1.0
            if drive.efficiency is not None:
                d[0:3] = drive.efficiency
                d[13] = 1.0
        elif drive.brake_damping is not None:
            d[6:9] = drive.brake_damping
            d[15] = 1.0
        if drive.load is not None:
            d[3:6] = drive.load
            d[14] = 1.0
        return d

    def __call__(self, state: pl.PlantState, command, drive: pl.Drive | None = None) -> pl.PlantState:
        queue = state.pending + (np.asarray(command, dtype=float),)
        y, applied = plant_period(self.F, self.I, state.x, state.xd, queue[0], self._drive(drive), self.L,
                                  self.powfn, self.io, self.hd)
        return pl.PlantState(state.k + 1, y[:3], y[3:], queue[1:], applied)


def make_stepper(params) -> Stepper:
    """A callable (state, command, drive=None) → PlantState equal to ``plant.transition`` with ``params``."""
    return Stepper(params)


# --- one controller step at a time (the controller node's per-tick law) ---------------------------------------

C_PREV, C_PREV2, C_INT, C_UPREV, C_SAMPLES = 0, 3, 6, 9, 12    # slots of the controller's state vector
C_SIZE = 13     # q_(k−1), q_(k−2), ∫c dt, previous command (3 each), samples seen (0, 1, 2 = enough)


@njit(cache=True, nogil=True)
def controller_step(P, I, st, q, rq, rqd, rqdd, rxd, rxdd, dt, dt2, L, powfn, io, hd):
    """``Controller.step(q, ref, dt)`` for the laws :func:`_pack_law` packs: the controller block of
    :func:`simulate` with its state in ``st`` (``C_*``, updated in place) and ``dt``, ``dt2`` = dt ** 2 (Python's
    pow, as BackwardDifference) given per call. Returns the clipped command."""
    q0, q1, q2 = q[0], q[1], q[2]
    n = st[C_SAMPLES]
    p0, p1, p2 = st[C_PREV], st[C_PREV + 1], st[C_PREV + 2]
    pp0, pp1, pp2 = st[C_PREV2], st[C_PREV2 + 1], st[C_PREV2 + 2]
    if n >= 1.0:                           # BackwardDifference: zero until enough samples exist
        qd0 = (q0 - p0) / dt
        qd1 = (q1 - p1) / dt
        qd2 = (q2 - p2) / dt
    else:
        qd0 = qd1 = qd2 = 0.0
    if n >= 2.0:
        qdd0 = (q0 - 2.0 * p0 + pp0) / dt2
        qdd1 = (q1 - 2.0 * p1 + pp1) / dt2
        qdd2 = (q2 - 2.0 * p2 + pp2) / dt2
    else:
        qdd0 = qdd1 = qdd2 = 0.0
    st[C_PREV2], st[C_PREV2 + 1], st[C_PREV2 + 2] = p0, p1, p2
    st[C_PREV], st[C_PREV + 1], st[C_PREV + 2] = q0, q1, q2
    st[C_SAMPLES] = min(n + 1.0, 2.0)
    u = np.empty(3)
    u[0], u[1], u[2], st[C_INT], st[C_INT + 1], st[C_INT + 2] = _law(
        P, I, q0, q1, q2, qd0, qd1, qd2, qdd0, qdd1, qdd2, rq, rqd, rqdd, rxd, rxdd, st[C_INT], st[C_INT + 1],
        st[C_INT + 2], st[C_UPREV], st[C_UPREV + 1], st[C_UPREV + 2], dt, L, io, hd, powfn)
    st[C_UPREV], st[C_UPREV + 1], st[C_UPREV + 2] = u[0], u[1], u[2]
    return u


def pack_controller(setup) -> tuple[np.ndarray, np.ndarray]:
    """(F, I) of the controller part alone (the slots :func:`controller_step` reads), from ``ControllerSetup``."""
    platform = setup.parts.get('platform', 'tapmp')
    if platform != 'tapmp' or len(setup.parts['command_limit']) != 3:
        raise UnsupportedConfig(f"the numba controller covers the TAPMP only, not platform {platform!r}; "
                                "use controller.engine: numpy")
    F = np.zeros(F_SIZE)
    I = np.zeros(I_SIZE, dtype=np.int64)
    _pack_law(build_controller(setup), F, I)
    return F, I


class CompiledController:
    """``config.build_controller(setup)`` compiled: ``step(q, ref, dt)`` returns what ``Controller.step`` returns,
    bit for bit, in a few µs, with the same state (encoder history, ∫c dt, previous command) in a vector.
    ``retune`` takes over the gains of another CompiledController of the same law and keeps the state, as
    ``Controller.retune`` does."""

    def __init__(self, setup) -> None:
        self.setup = setup
        self.name = setup.law
        self.F, self.I = pack_controller(setup)
        self.command_limit = np.asarray(setup.parts['command_limit'], dtype=float)
        self.needs_task = int(self.I[I_COMP]) == COMP_DYNAMICS
        self.L, self.powfn = numpy_loops(), libm_pow()
        self.io = np.zeros(8)
        hd = np.empty(6, dtype=np.int64)
        hd[:] = (self.io.ctypes.data, self.io.ctypes.data + 32, 3, 1, 8, 8)
        self.hd = hd
        self.st = np.zeros(C_SIZE)
        self._previous: np.ndarray | None = None
        z = np.zeros(3)
        self.step(z, Reference(z, z, z, z, z, z), setup.servo_period)      # compile (or load the cache) now
        self.reset()

    @property
    def previous_command(self) -> np.ndarray | None:
        return self._previous

    def reset(self) -> None:
        self.st[:] = 0.0
        self._previous = None

    def retune(self, new: 'CompiledController') -> None:
        if not isinstance(new, CompiledController):
            raise TypeError(f'a compiled controller takes the gains of a CompiledController, not {type(new).__name__}')
        if self.name != new.name:
            raise ValueError(f'cannot retune {self.name} with the gains of {new.name}')
        self.setup, self.F, self.I, self.command_limit = new.setup, new.F, new.I, new.command_limit

    def step(self, q, ref, dt: float) -> np.ndarray:
        if self.needs_task and (ref.xd is None or ref.xdd is None):
            raise ValueError('dynamics compensation needs the task-space reference (ẋ_d, ẍ_d)')
        f8 = np.float64
        xd = ref.xd if self.needs_task else ref.q     # read only by the dynamics compensation
        xdd = ref.xdd if self.needs_task else ref.q
        u = controller_step(self.F, self.I, self.st, np.asarray(q, dtype=f8), np.asarray(ref.q, dtype=f8),
                            np.asarray(ref.qd, dtype=f8), np.asarray(ref.qdd, dtype=f8), np.asarray(xd, dtype=f8),
                            np.asarray(xdd, dtype=f8), float(dt), float(dt) ** 2, self.L, self.powfn, self.io,
                            self.hd)
        self._previous = u
        return u


def make_controller_stepper(setup) -> CompiledController:
    """An object with ``step(q, ref, dt) -> command`` equal to ``config.build_controller(setup).step``."""
    return CompiledController(setup)

# --- the loops numpy itself calls ------------------------------------------------------------------------------

_KEEP: list = []        # the call-info capsules own the loop contexts: keep them alive for the process
_LOOPS: np.ndarray | None = None


def numpy_loops() -> np.ndarray:
    """(2, 3) int64: (strided loop, context, auxdata) addresses of np.tanh and np.arcsin for float64 → float64,
    from numpy's ``_resolve_dtypes_and_context`` / ``_get_strided_loop`` (the NEP 43 hooks meant for JITs)."""
    global _LOOPS
    if _LOOPS is None:
        get = ctypes.pythonapi.PyCapsule_GetPointer
        get.restype, get.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
        f8 = np.dtype(np.float64)
        rows = []
        for uf in (np.tanh, np.arcsin):
            _, info = uf._resolve_dtypes_and_context((f8, f8))
            uf._get_strided_loop(info, fixed_strides=(8, 8))
            _KEEP.append(info)
            ptr = get(info, b'numpy_1.24_ufunc_call_info')
            words = (ctypes.c_void_p * 3).from_address(ptr)
            flags = (ctypes.c_bool * 1).from_address(ptr + 3 * ctypes.sizeof(ctypes.c_void_p))
            if flags[0]:
                raise UnsupportedConfig(f'numpy\'s {uf.__name__} loop needs the Python API')
            rows.append([words[0] or 0, words[1] or 0, words[2] or 0])
        _LOOPS = np.array(rows, dtype=np.int64)
    return _LOOPS


_POW: int | None = None


def libm_pow() -> int:
    """Address of the C library's pow (what a numpy scalar's ``** 2`` and Python's float ``**`` call)."""
    global _POW
    if _POW is None:
        lib = ctypes.CDLL(ctypes.util.find_library('m') or 'libm.so.6')
        _POW = ctypes.cast(lib.pow, ctypes.c_void_p).value
    return _POW


# --- self-check: each emulated primitive against numpy -----------------------------------------------------

@njit(cache=True)
def _probe(kind, A, V, L, powfn):
    """Apply primitive ``kind`` to each row: A (n, 9) matrices row-major, V (n, 3) vectors → (n, 9)."""
    n = A.shape[0]
    out = np.zeros((n, 9))
    io = np.zeros(8)
    hd = np.empty(6, dtype=np.int64)
    hd[0] = io.ctypes.data
    hd[1] = io.ctypes.data + 32
    hd[2] = 3
    hd[3] = 1
    hd[4] = 8
    hd[5] = 8
    for r in range(n):
        M = (A[r, 0], A[r, 1], A[r, 2], A[r, 3], A[r, 4], A[r, 5], A[r, 6], A[r, 7], A[r, 8])
        v0, v1, v2 = V[r, 0], V[r, 1], V[r, 2]
        if kind == 0:
            out[r, 0], out[r, 1], out[r, 2] = _gemv_c(M, v0, v1, v2)
        elif kind == 1:
            out[r, 0], out[r, 1], out[r, 2] = _gemv_tn(M, v0, v1, v2)
        elif kind == 2:
            B = (V[r, 0], V[r, 1], V[r, 2], A[r, 2], A[r, 0], A[r, 1], V[r, 2], V[r, 0], V[r, 1])
            X = _gemm_tn(M, B)
            for i in range(9):
                out[r, i] = X[i]
        elif kind == 3:
            out[r, 0], out[r, 1], out[r, 2] = _solve3(M, v0, v1, v2)
        elif kind == 4:
            out[r, 0], out[r, 1], out[r, 2] = _tanh3(v0, v1, v2, L, io, hd)
        elif kind == 5:
            out[r, 0] = _arcsin(v0, L, io, hd)
        elif kind == 6:
            out[r, 0], out[r, 1] = np.sin(v0), np.cos(v0)
        else:
            out[r, 0] = _call_d_dd(powfn, v0, 2.0)
    return out


def exactness_report(n: int = 2000, seed: int = 0) -> dict[str, float]:
    """Share of random cases in which each compiled primitive equals numpy bit for bit (1.0 = all).

    The fused engine equals the reference path exactly only if every entry is 1.0 on this machine; a lower value
    names what changed (e.g. another OpenBLAS kernel or numpy's SIMD dispatch after an upgrade).
    """
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, 9))
    V = rng.normal(size=(n, 3))
    L, pw = numpy_loops(), libm_pow()
    B = np.stack([V[:, 0], V[:, 1], V[:, 2], A[:, 2], A[:, 0], A[:, 1], V[:, 2], V[:, 0], V[:, 1]], 1)
    Ms = A.reshape(n, 3, 3)
    # matrices of the shapes the loop solves: J(x), J(x)ᵀ and M(x) at random B
    th = rng.uniform(-0.3, 0.3, n)
    J = np.stack([kin.jacobian(np.array([0.0, 0.0, b]), 0.09) for b in th])
    JT = np.ascontiguousarray(np.transpose(J, (0, 2, 1)))
    from ..tapmp import dynamics as dyn
    Mx = np.stack([dyn.inertia(np.array([0.0, 0.0, b]), TapmpParams(), 'exact') for b in th])
    t = np.concatenate([rng.uniform(-25.0, 25.0, (n, 3)), rng.uniform(-0.05, 0.05, (n // 4, 3))])[:n]
    checks = {
        'A @ v (dgemv_t)': (_probe(0, A, V, L, pw)[:, :3], [Ms[i] @ V[i] for i in range(n)]),
        'A.T @ v (dgemv_n)': (_probe(1, A, V, L, pw)[:, :3], [Ms[i].T @ V[i] for i in range(n)]),
        'A.T @ B (dgemm)': (_probe(2, A, V, L, pw), [(Ms[i].T @ B[i].reshape(3, 3)).ravel() for i in range(n)]),
        'solve (random)': (_probe(3, A, V, L, pw)[:, :3], [np.linalg.solve(Ms[i], V[i]) for i in range(n)]),
        'solve J, Jᵀ, M(x)': (np.concatenate([_probe(3, X.reshape(n, 9), V, L, pw)[:, :3] for X in (J, JT, Mx)]),
                              [np.linalg.solve(X[i], V[i]) for X in (J, JT, Mx) for i in range(n)]),
        'tanh': (_probe(4, A, t, L, pw)[:, :3], np.tanh(t)),
        'arcsin': (_probe(5, A, V * 0.2, L, pw)[:, :1], np.arcsin(V[:, :1] * 0.2)),
        'sin, cos': (_probe(6, A, V * 0.2, L, pw)[:, :2], np.stack([np.sin(V[:, 0] * 0.2), np.cos(V[:, 0] * 0.2)], 1)),
        'scalar ** 2 (pow)': (_probe(7, A, np.cos(V * 0.2), L, pw)[:, :1],
                              [[np.cos(np.float64(v)) ** 2] for v in V[:, 0] * 0.2]),
    }
    return {name: float(np.mean(np.all(got == np.asarray(want, dtype=float).reshape(got.shape), axis=1)))
            for name, (got, want) in checks.items()}


# --- one run --------------------------------------------------------------------------------------------------

def fill(cfg: RunConfig, ref: dict[str, np.ndarray], cab, q_meas: np.ndarray, command: np.ndarray,
         applied: np.ndarray, x_true: np.ndarray) -> None:
    """``runner.run``'s loop: fill the four (N, 3) arrays and bring the :class:`~parasync_core.cabinet.Cabinet`
    ``cab`` to the state the loop leaves it in (events, trip, maximum following error)."""
    F, I = pack(cfg)
    status = np.zeros(2, dtype=np.int64)
    hit = np.zeros(len(q_meas), dtype=np.bool_)
    max_fe = np.zeros(3)
    simulate(F, I, *reference_views(ref), draw_noise(cfg), start_vector(cfg), numpy_loops(), libm_pow(),
             q_meas, command, applied, x_true, hit, status, max_fe)
    replay_cabinet(cab, ref['q'], q_meas, command, hit, max_fe, int(status[0]), int(status[1]))


def replay_cabinet(cab, q_ref: np.ndarray, q_meas: np.ndarray, command: np.ndarray, hit: np.ndarray,
                   max_fe: np.ndarray, trip_tick: int, trip: int) -> None:
    """Hand the reference Cabinet the ticks on which one of its checks fires (warning, fatal, soft limit,
    rejected command), in the loop's order, so that its events and status are its own. Without faults the
    Cabinet never changes a reading; the kernel has already applied the trip to the physics (and this checks
    that both saw the same one)."""
    for k in np.flatnonzero(hit).tolist():
        cab.check_limits(k, q_meas[k], q_ref[k])
        if not np.all(np.isfinite(command[k])):
            cab.drive(k, command[k])
    if len(q_meas):
        cab.max_following = max_fe.copy()
        cab.last_reading = q_meas[-1].copy()
    tripped = [e['tick'] for e in cab.events if e['event'] == 'amplifiers_disabled']
    if (tripped[:1] != ([trip_tick] if trip_tick >= 0 else [])) or cab.trip != TRIP_REASONS.get(trip):
        raise RuntimeError(f'fast engine and cabinet disagree on the trip: kernel tick {trip_tick} '
                           f'({TRIP_REASONS.get(trip)}), cabinet {tripped[:1]} ({cab.trip})')
