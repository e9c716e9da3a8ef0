"""The cabinet around the physics: what a motion controller's firmware does besides closing the loop.

Every servo tick the plant passes through two checkpoints:

``read``   encoder faults (stuck, dropout, noise burst) change what the encoders report; then the following
           error e = q_d − q of each motor is checked against a warning and a fatal level (PMAC's Ixx12 / Ixx11)
           and the reading against the soft position limits. A fatal following error, a soft-limit violation or
           an encoder dropout disables the amplifiers.
``drive``  the command is validated (NaN or infinite: rejected, never integrated, a fault), held when it is
           missing (zero-order hold) and counted by the watchdog (no valid command for ``watchdog_ticks``
           periods: amplifiers disabled), delayed by an injected extra delay, saturated and quantized like a DAC,
           and turned into a :class:`~parasync_core.plant.Drive` (efficiency loss, load step, disabled
           amplifiers coasting or braking).

Faults are scheduled in sim time or started on request (``trigger``, the plant node's services); e-stop and
re-enable likewise. Every fault, trip, warning and state change is an event ``{"tick", "t", "event", ...}``
in :attr:`Cabinet.events`, which the plant node publishes and the bag keeps. Pure and deterministic: the same
ticks, the same events — in the in-process runner and under the node graph.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from operator import gt, le, sub

import numpy as np

from .plant import Drive

FLOAT64 = np.dtype(np.float64)
FAULT_KINDS = ('encoder_stuck', 'encoder_dropout', 'noise_burst', 'efficiency', 'load_step', 'command_delay')


@dataclass(frozen=True)
class Fault:
    """One injected fault. ``motors`` are 1-based (q1 …), empty = all; ``start`` = inf: only on request.

    value: noise_burst → extra noise std [m]; efficiency → α; load_step → force [N]; command_delay → extra
    ticks; unused for encoder_stuck / encoder_dropout.
    """

    name: str
    kind: str
    start: float = np.inf
    duration: float = np.inf
    motors: tuple[int, ...] = ()
    value: float = 0.0


@dataclass(frozen=True)
class SafetyParams:
    """Limits and behaviour of the cabinet (SI; inf / 0 switch a check off)."""

    following_warning: tuple[float, ...] = (np.inf, np.inf, np.inf)   # m
    following_fatal: tuple[float, ...] = (np.inf, np.inf, np.inf)     # m
    soft_min: tuple[float, ...] = (-np.inf, -np.inf, -np.inf)         # m
    soft_max: tuple[float, ...] = (np.inf, np.inf, np.inf)            # m
    watchdog_ticks: int = 0                  # no valid command for this many periods → disable (0: off)
    command_wait: float = 1.0                # lock-step: wall s to wait for a command before it counts missing
    disabled: str = 'coast'                  # coast | brake
    brake_damping: tuple[float, ...] = (0.0, 0.0, 0.0)               # N·s/m per motor when braking
    dac_bits: int = 0                        # DAC resolution over ±dac_full_scale (0: no quantization)
    dac_full_scale: float = np.inf           # command units
    faults: tuple[Fault, ...] = field(default=())


def dac(command: np.ndarray, bits: int, full_scale: float) -> np.ndarray:
    """Saturate to ±full_scale and quantize to 2^bits levels (LSB = full_scale / 2^(bits−1))."""
    u = np.clip(command, -full_scale, full_scale)
    if bits <= 0 or not np.isfinite(full_scale):
        return u
    lsb = full_scale / 2 ** (bits - 1)
    return np.clip(np.round(u / lsb), -2 ** (bits - 1), 2 ** (bits - 1) - 1) * lsb


def all_finite(command: np.ndarray | list) -> bool:
    """``np.all(np.isfinite(command))``; a float vector is checked element by element (no temporary arrays)."""
    if isinstance(command, np.ndarray) and command.ndim == 1 and command.dtype.kind == 'f':
        return all(map(math.isfinite, command.tolist()))
    return bool(np.all(np.isfinite(command)))


def float_vector(a: np.ndarray | list, n: int) -> list[float] | None:
    """The n values of a (native) float64 vector as Python floats, whose arithmetic and comparisons are the
    same IEEE double operations with less overhead; None for any other dtype or shape."""
    a = np.asarray(a)
    if a.dtype is not FLOAT64 or a.ndim != 1:
        return None
    values = a.tolist()
    return values if len(values) == n else None


def per_motor_limits(p: SafetyParams, n: int) -> tuple[list[float], ...] | None:
    """(fatal, warning, soft_min, soft_max) of the motors as floats for the scalar checks; None unless every
    limit has one value per motor."""
    limits = [np.asarray(v, dtype=float) for v in (p.following_fatal, p.following_warning, p.soft_min, p.soft_max)]
    if any(v.shape != (n,) for v in limits):
        return None
    return tuple(v.tolist() for v in limits)


def saturation_only(p: SafetyParams) -> float | None:
    """full_scale of a DAC that only saturates (no quantization, 0 < full_scale < inf), else None."""
    fs = float(p.dac_full_scale)
    return fs if p.dac_bits == 0 and 0.0 < fs < math.inf else None


class Cabinet:
    """Safety supervision and fault injection of one plant; see the module docstring.

    The plant node runs ``read`` and ``drive`` every servo tick (its Python bounds the lock-step graph's
    ticks/s), so a quiet tick is cheap: without configured faults there is no fault bookkeeping, a tick on which
    no check fires compares the limits on Python floats, and a saturation-only DAC clips on Python floats. The
    same IEEE operations, so bit for bit the results of the array code, which handles every other tick.
    """

    def __init__(self, params: SafetyParams, n: int, servo_period: float, encoder_lsb: float = 0.0):
        self.p = params
        self.n = n
        self.ts = servo_period
        self.lsb = encoder_lsb
        self.enabled = True
        self.trip: str | None = None
        self.events: list[dict] = []
        self.started: dict[str, int] = {f.name: self.tick_of(f.start) for f in params.faults
                                         if np.isfinite(f.start)}
        self.last_reading: np.ndarray | None = None
        self.last_command = np.zeros(n)
        self.missing = 0
        self.delayed: deque[np.ndarray] = deque()
        self.warning = np.zeros(n, dtype=bool)
        self.max_following = np.zeros(n)
        self.announced: set[str] = set()
        self.limits = per_motor_limits(params, n)
        self.has_dac = bool(params.dac_bits or np.isfinite(params.dac_full_scale))
        self.saturation = saturation_only(params)

    # -- helpers ------------------------------------------------------------------------------------------
    def tick_of(self, t: float) -> int:
        return int(round(t / self.ts))

    def event(self, k: int, name: str, **fields) -> None:
        self.events.append({'tick': k, 't': k * self.ts, 'event': name, **fields})

    def mask(self, f: Fault) -> np.ndarray:
        m = np.zeros(self.n, dtype=bool)
        m[[i - 1 for i in f.motors] if f.motors else slice(None)] = True
        return m

    def active(self, k: int) -> list[Fault]:
        """Faults active at tick k (announcing each start and end once)."""
        out = []
        for f in self.p.faults:
            k0 = self.started.get(f.name)
            if k0 is None or k < k0:
                continue
            end = k0 + self.tick_of(f.duration) if np.isfinite(f.duration) else None
            if end is not None and k >= end:
                if f.name + ':end' not in self.announced:
                    self.announced.add(f.name + ':end')
                    self.event(k, 'fault_cleared', fault=f.name, kind=f.kind)
                continue
            if f.name not in self.announced:
                self.announced.add(f.name)
                self.event(k, 'fault_injected', fault=f.name, kind=f.kind, motors=list(f.motors), value=f.value)
            out.append(f)
        return out

    def disable(self, k: int, reason: str, **fields) -> None:
        if self.enabled:
            self.enabled = False
            self.trip = reason
            self.event(k, 'amplifiers_disabled', reason=reason, mode=self.p.disabled, **fields)

    # -- requests (the plant node's services) -------------------------------------------------------------
    def trigger(self, name: str, k: int) -> None:
        """Start a fault now (a scheduled one may be started early, a running one is left alone)."""
        if name not in {f.name for f in self.p.faults}:
            raise KeyError(f'no fault named {name!r} (configured: {[f.name for f in self.p.faults]})')
        if name not in self.started or self.started[name] > k:
            self.started[name] = k
            self.announced.discard(name)
            self.announced.discard(name + ':end')

    def estop(self, k: int) -> None:
        self.event(k, 'estop')
        self.disable(k, 'estop')

    def enable(self, k: int) -> bool:
        """Re-enable the amplifiers (refused while an encoder dropout is active)."""
        if any(f.kind == 'encoder_dropout' for f in self.active(k)):
            self.event(k, 'enable_refused', reason='encoder dropout active')
            return False
        self.enabled, self.trip, self.missing = True, None, 0
        self.warning[:] = False
        self.event(k, 'amplifiers_enabled')
        return True

    # -- the two checkpoints ------------------------------------------------------------------------------
    def read(self, k: int, q: np.ndarray, q_ref: np.ndarray | None, rng: np.random.Generator) -> np.ndarray:
        """What the encoders report at tick k, after faults; checks following error and soft limits."""
        q = np.array(q, dtype=float)
        if self.p.faults:
            self.encoder_faults(k, q, rng)
        self.last_reading = q
        self.check_limits(k, q, q_ref)
        return q

    def encoder_faults(self, k: int, q: np.ndarray, rng: np.random.Generator) -> None:
        """Apply the encoder faults active at tick k to the reading q (in place)."""
        for f in self.active(k):
            m = self.mask(f)
            if f.kind == 'noise_burst':
                q[m] += rng.normal(0.0, f.value, int(m.sum()))
                if self.lsb > 0:
                    q[m] = self.lsb * np.round(q[m] / self.lsb)
            elif f.kind in ('encoder_stuck', 'encoder_dropout') and self.last_reading is not None:
                q[m] = self.last_reading[m]
                if f.kind == 'encoder_dropout':
                    self.disable(k, 'encoder_dropout', motors=[int(i) + 1 for i in np.flatnonzero(m)])

    def check_limits(self, k: int, q: np.ndarray, q_ref: np.ndarray | None) -> None:
        """Following error |q_ref − q| against the warning and fatal levels (and its running maximum), the
        reading q against the soft limits; a fatal error or a violation disables the amplifiers."""
        if not self.within_limits(q, q_ref):
            self.report_limits(k, q, q_ref)

    def within_limits(self, q: np.ndarray, q_ref: np.ndarray | None) -> bool:
        """The healthy tick in scalar arithmetic: True (and the running maximum updated) when no check of
        :meth:`report_limits` can fire; False, changing nothing, otherwise: a check fires, a value is NaN, or
        q, q_ref are not float64 vectors of n values (the array code then decides, as it always did)."""
        qs = float_vector(q, self.n)
        if self.limits is None or qs is None:
            return False
        fatal, warning, lo, hi = self.limits
        if not (all(map(le, lo, qs)) and all(map(le, qs, hi))):
            return False
        if q_ref is None:
            return True
        rs = float_vector(q_ref, self.n)
        if rs is None:
            return False
        fe = list(map(abs, map(sub, rs, qs)))                  # |q_ref − q|, as np.abs(q_ref − q)
        if not all(map(le, fe, fatal)):
            return False
        if not all(map(le, fe, warning)) and not all(e <= w or warned for e, w, warned
                                                     in zip(fe, warning, self.warning.tolist())):
            return False
        if not all(map(gt, self.max_following.tolist(), fe)):  # a new maximum
            self.max_following = np.maximum(self.max_following, fe)
        return True

    def report_limits(self, k: int, q: np.ndarray, q_ref: np.ndarray | None) -> None:
        """:meth:`check_limits` in array arithmetic, with its events (the ticks a check fires)."""
        if q_ref is not None:
            fe = np.abs(np.asarray(q_ref) - q)
            self.max_following = np.maximum(self.max_following, fe)
            fatal = fe > np.asarray(self.p.following_fatal)
            if fatal.any():
                self.disable(k, 'fatal_following_error', motors=(np.flatnonzero(fatal) + 1).tolist(),
                             error=fe[fatal].tolist())
            warn = (fe > np.asarray(self.p.following_warning)) & ~self.warning
            for i in np.flatnonzero(warn):
                self.event(k, 'following_error_warning', motor=int(i) + 1, error=float(fe[i]))
            self.warning |= warn
        out = (q < np.asarray(self.p.soft_min)) | (q > np.asarray(self.p.soft_max))
        if out.any():
            self.disable(k, 'soft_limit', motors=(np.flatnonzero(out) + 1).tolist(), position=q[out].tolist())

    def drive(self, k: int, command: np.ndarray | None) -> tuple[np.ndarray, Drive | None]:
        """The command the amplifiers get for tick k and how they act; None for the plain, healthy case."""
        if command is None:
            self.missing += 1
            if self.missing == 1:
                self.event(k, 'command_missing')
            if self.p.watchdog_ticks and self.missing >= self.p.watchdog_ticks:
                self.disable(k, 'watchdog', missing_ticks=self.missing)
        elif not all_finite(command):
            self.event(k, 'command_rejected', reason='not finite', command=[repr(float(c)) for c in command])
            self.disable(k, 'invalid_command')
        else:
            if self.missing:
                self.event(k, 'command_resumed', missing_ticks=self.missing)
            self.missing = 0
            self.last_command = np.asarray(command, dtype=float)
        u = self.last_command
        faults = self.active(k) if self.p.faults else []
        if faults or self.delayed:
            u = self.delay(u, faults)
        if self.has_dac:
            u = self.dac_output(u)
        if not self.enabled:
            brake = np.asarray(self.p.brake_damping) if self.p.disabled == 'brake' else None
            return np.zeros(self.n), Drive(enabled=False, brake_damping=brake)
        return u, (self.fault_drive(faults) if faults else None)

    def delay(self, u: np.ndarray, faults: list[Fault]) -> np.ndarray:
        """The command through the injected extra delay (zeros until the delay line has filled)."""
        extra = int(max((f.value for f in faults if f.kind == 'command_delay'), default=0))
        if extra or self.delayed:
            self.delayed.append(u)
            while len(self.delayed) > extra + 1:
                self.delayed.popleft()
            u = self.delayed[0] if len(self.delayed) > extra else np.zeros(self.n)
        return u

    def dac_output(self, u: np.ndarray) -> np.ndarray:
        """:func:`dac` of the command; a saturation-only DAC in scalar arithmetic (the same values: clipping
        a non-NaN value to ±full_scale with full_scale > 0 has one exact result)."""
        fs = self.saturation
        if fs is None or u.ndim != 1:
            return dac(u, self.p.dac_bits, self.p.dac_full_scale)
        out = []
        for x in u.tolist():
            if -fs < x < fs:
                out.append(x)
            elif x >= fs:
                out.append(fs)
            elif x <= -fs:
                out.append(-fs)
            else:                                   # NaN
                return dac(u, self.p.dac_bits, self.p.dac_full_scale)
        return np.array(out)

    def fault_drive(self, faults: list[Fault]) -> Drive | None:
        """Efficiency loss and load steps of the active faults; None if they change nothing."""
        eff, load = np.ones(self.n), np.zeros(self.n)
        for f in faults:
            if f.kind == 'efficiency':
                eff[self.mask(f)] = f.value
            elif f.kind == 'load_step':
                load[self.mask(f)] += f.value
        if np.all(eff == 1.0) and not load.any():
            return None
        return Drive(efficiency=None if np.all(eff == 1.0) else eff, load=load if load.any() else None)

    def status(self) -> dict:
        """Amplifier state and supervision counters (for diagnostics and the run's summary)."""
        return {'enabled': self.enabled, 'trip': self.trip, 'missing_commands': self.missing,
                'max_following_error': self.max_following.tolist(),
                'active_faults': sorted(n for n in self.announced if ':' not in n and n + ':end' not in self.announced)}
