# Copyright 2026 ParaSync developers
# SPDX-License-Identifier: Apache-2.0
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The cabinet around the physics: what a motion controller's firmware does besides closing the loop.

Every servo tick the plant passes through two checkpoints:

``read``   encoder faults (stuck, dropout, noise burst) change what the encoders report; then the following
           error e = q_d − q of each joint is checked against a warning and a fatal level (PMAC's Ixx12 / Ixx11)
           and the reading against the soft position limits. A fatal following error, a soft-limit violation or
           an encoder dropout disables the amplifiers.
``drive``  the command is validated (NaN or infinite: rejected, never integrated, a fault), held when it is
           missing (zero-order hold) and counted by the watchdog (no valid command for ``watchdog_ticks``
           periods: amplifiers disabled), delayed by an injected extra delay, saturated and quantized like a DAC,
           and turned into the plant's Drive (:func:`~parasync_core.sim.plant.new_drive`: efficiency loss, load
           step, disabled amplifiers coasting or braking). A load step is an external effort: it acts whether the
           amplifiers are enabled or not.

Faults are scheduled in sim time or started on request (:meth:`Cabinet.trigger`, the plant node's services);
e-stop and re-enable likewise. The checks are kernels (:mod:`parasync_core.kernels`): the same code runs inside
the compiled in-process loop and, tick by tick, in the plant node. They write every fault, trip, warning and state
change as a numeric row into an event buffer; :meth:`Cabinet.events` turns the rows into the events
``{"tick", "t", "event", ...}`` that the plant node publishes and the bag keeps — one formatter for both.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
import numpy as np

from ..kernels import all_finite, clip, kernel, rint
from ..structs import MAX_DELAY, MAX_FAULTS, Struct
from .plant import new_drive

FAULT_KINDS = ('encoder_stuck', 'encoder_dropout', 'noise_burst', 'efficiency', 'load_step', 'command_delay')
STUCK, DROPOUT, BURST, EFFICIENCY, LOAD, DELAY = range(6)
DISABLED_MODES = ('coast', 'brake')

# event rows: (tick, code, argument, a_0 … a_(n−1), b_0 … b_(n−1))
EV_INJECTED, EV_CLEARED, EV_DISABLED, EV_WARNING, EV_MISSING, EV_RESUMED, EV_REJECTED, EV_ESTOP, EV_ENABLED, \
    EV_REFUSED = range(1, 11)
REASONS = ('', 'fatal_following_error', 'soft_limit', 'encoder_dropout', 'watchdog', 'invalid_command', 'estop')
R_FATAL, R_SOFT, R_DROPOUT, R_WATCHDOG, R_INVALID, R_ESTOP = range(1, 7)
#: exit status of a run that completed but whose cabinet disabled the amplifiers on the way
#: (README "When things go wrong: exit status")
EXIT_CABINET_STOPPED = 4
# counters of the state
C_ENABLED, C_TRIP, C_MISSING, C_HAS_LAST, C_DELAYED, C_EVENTS, C_OVERFLOW = range(7)


@dataclass(frozen=True)
class Fault:
    """One injected fault. ``motors`` are 1-based (q1 …), empty = all; ``start`` = inf: only on request.

    value: noise_burst → extra noise std [m or rad]; efficiency → α; load_step → effort [N or N·m]; command_delay
    → extra ticks; unused for encoder_stuck / encoder_dropout.
    """

    name: str
    kind: str
    start: float = math.inf
    duration: float = math.inf
    motors: tuple[int, ...] = ()
    value: float = 0.0


@dataclass(frozen=True)
class SafetyParams:
    """Limits and behaviour of the cabinet (SI; inf / 0 switch a check off). Vectors: one value per joint."""

    following_warning: tuple[float, ...]
    following_fatal: tuple[float, ...]
    soft_min: tuple[float, ...]
    soft_max: tuple[float, ...]
    brake_damping: tuple[float, ...]
    watchdog_ticks: int = 0                  # no valid command for this many periods → disable (0: off)
    command_wait: float = 60.0               # lock-step: wall s to wait for a command before it counts missing
    disabled: str = 'coast'                  # coast | brake
    dac_bits: int = 0                        # DAC resolution over ±dac_full_scale (0: no quantization)
    dac_full_scale: float = math.inf         # command units
    faults: tuple[Fault, ...] = field(default=())

    @classmethod
    def off(cls, n: int, **kw) -> 'SafetyParams':
        """Every check off for n joints (the values ``kw`` given aside)."""
        inf = (math.inf,) * n
        base = dict(following_warning=inf, following_fatal=inf, soft_min=(-math.inf,) * n, soft_max=inf,
                    brake_damping=(0.0,) * n)
        return cls(**{**base, **kw})


EVENT_ROWS = 256                 # rows of a cabinet's event buffer (drained every tick, or when nearly full)


def tick_of(t: float, servo_period: float) -> int:
    """The tick of sim time ``t`` (−1 for inf: never)."""
    return int(round(t / servo_period)) if math.isfinite(t) else -1


def dac_params(bits: int, full_scale: float) -> tuple[int, float, float, float]:
    """(mode, LSB, lowest code, highest code) of a DAC with ``bits`` over ±``full_scale``; mode 0: none (an infinite
    full scale: the clamp switched off), 1: saturation, 2: saturation + quantization. Codes over an infinite range
    have no LSB: ``bits`` > 0 needs a finite full scale."""
    if bits > 0 and not math.isfinite(full_scale):
        raise ValueError(f'a {bits}-bit DAC needs a finite full scale, got {full_scale}')
    if bits > 0:
        return 2, full_scale / 2 ** (bits - 1), -2.0 ** (bits - 1), 2.0 ** (bits - 1) - 1.0
    return (1 if math.isfinite(full_scale) else 0), 0.0, 0.0, 0.0


def cabinet_params(p: SafetyParams, n: int, servo_period: float, lsb: float) -> Struct:
    """What the kernels read of the cabinet: limits per joint, the DAC, the fault table (``fault_count`` rows of
    kind — FAULT_KINDS index —, start and duration in ticks (−1: on request / until the end), joint mask, value)."""
    if len(p.faults) > MAX_FAULTS:
        raise ValueError(f'at most {MAX_FAULTS} faults, got {len(p.faults)}')
    mode, dac_lsb, lo, hi = dac_params(p.dac_bits, p.dac_full_scale)
    kind, start, ticks = (np.full(MAX_FAULTS, -1, dtype=np.int64) for _ in range(3))
    mask, value = np.zeros((MAX_FAULTS, n)), np.zeros(MAX_FAULTS)
    for i, f in enumerate(p.faults):
        kind[i], start[i], ticks[i] = FAULT_KINDS.index(f.kind), tick_of(f.start, servo_period), \
            tick_of(f.duration, servo_period)
        mask[i, [m - 1 for m in f.motors] if f.motors else slice(None)] = 1.0
        value[i] = f.value
    f8 = lambda v: np.asarray(v, dtype=float)  # noqa: E731
    return Struct('CabinetParams', servo_period=float(servo_period), lsb=float(lsb),
                  warning=f8(p.following_warning), fatal=f8(p.following_fatal), soft_min=f8(p.soft_min),
                  soft_max=f8(p.soft_max), watchdog=int(p.watchdog_ticks), brake=p.disabled == 'brake',
                  brake_damping=f8(p.brake_damping), dac_mode=mode, dac_full_scale=float(p.dac_full_scale),
                  dac_lsb=dac_lsb, dac_lo=lo, dac_hi=hi, fault_count=len(p.faults), fault_kind=kind,
                  fault_start=start, fault_ticks=ticks, fault_mask=mask, fault_value=value)


def new_state(cp: Struct, n: int) -> Struct:
    """A cabinet with its amplifiers enabled, nothing read or commanded yet:

    counters       C_* (enabled, trip reason, missing commands, a reading exists, delay-line length, event rows,
                   overflow)
    last_reading   (n,)  the last reading;  last_command (n,) the last valid command (held while none comes)
    warned         (n,)  1 once a joint's following-error warning was announced (until re-enabled)
    max_following  (n,)  running maximum of |q_d − q|
    delayed        (MAX_DELAY + 1, n) the injected extra delay line, oldest first
    started        (MAX_FAULTS,) start tick of each fault (−1: not started); announced: bit 1 start, bit 2 end
    events         (EVENT_ROWS, 3 + 2n) event rows;  u_out (n,) the command the amplifiers get;  drive (Drive)
    """
    counters = np.zeros(7, dtype=np.int64)
    counters[C_ENABLED] = 1
    return Struct('CabinetState', counters=counters, last_reading=np.zeros(n), last_command=np.zeros(n),
                  warned=np.zeros(n), max_following=np.zeros(n), delayed=np.zeros((MAX_DELAY + 1, n)),
                  started=cp.fault_start.copy(), announced=np.zeros(MAX_FAULTS, dtype=np.int64),
                  events=np.zeros((EVENT_ROWS, 3 + 2 * n)), u_out=np.zeros(n), drive=new_drive(n))


def events_per_tick(n: int) -> int:
    """At most this many event rows in one tick: a start and an end per fault, a warning per joint, a trip, a
    rejected, missing or resumed command, an e-stop, a re-enable."""
    return 2 * MAX_FAULTS + n + 8


# --- kernels ----------------------------------------------------------------------------------------------

@kernel
def emit(cs, k: int, code: int, arg: float) -> int:
    """Append an event row (its a/b values zero); returns its index, −1 if the buffer is full (then the overflow
    flag is set: the caller drains the rows more often than it did)."""
    r = cs.counters[C_EVENTS]
    if r >= cs.events.shape[0]:
        cs.counters[C_OVERFLOW] = 1
        return -1
    cs.counters[C_EVENTS] = r + 1
    row = cs.events[r]
    for j in range(row.shape[0]):
        row[j] = 0.0
    row[0] = k
    row[1] = code
    row[2] = arg
    return r


@kernel
def disable(cs, k: int, reason: int) -> int:
    """Disable the amplifiers (if enabled) and announce why; the event row's index, or −1."""
    if cs.counters[C_ENABLED] == 0:
        return -1
    cs.counters[C_ENABLED] = 0
    cs.counters[C_TRIP] = reason
    return emit(cs, k, EV_DISABLED, reason)


@kernel
def fault_active(cs, cp, k: int, f: int) -> bool:
    """Whether fault ``f`` acts at tick k, announcing its start and its end once each."""
    k0 = cs.started[f]
    if k0 < 0 or k < k0:
        return False
    if cp.fault_ticks[f] >= 0 and k >= k0 + cp.fault_ticks[f]:
        if cs.announced[f] & 2 == 0:
            cs.announced[f] = cs.announced[f] | 2
            emit(cs, k, EV_CLEARED, f)
        return False
    if cs.announced[f] & 1 == 0:
        cs.announced[f] = cs.announced[f] | 1
        emit(cs, k, EV_INJECTED, f)
    return True


@kernel
def encoder_faults(cs, cp, k: int, q, zb) -> None:
    """q ← the reading after the active encoder faults (in configuration order); ``zb``: this tick's normals of
    the noise bursts."""
    n = len(q)
    for f in range(cp.fault_count):
        if not fault_active(cs, cp, k, f):
            continue
        kind = cp.fault_kind[f]
        if kind == BURST:
            for i in range(n):
                if cp.fault_mask[f, i] != 0.0:
                    q[i] = q[i] + (0.0 + cp.fault_value[f] * zb[i])
                    if cp.lsb > 0.0:
                        q[i] = cp.lsb * rint(q[i] / cp.lsb)
        elif (kind == STUCK or kind == DROPOUT) and cs.counters[C_HAS_LAST] != 0:
            for i in range(n):
                if cp.fault_mask[f, i] != 0.0:
                    q[i] = cs.last_reading[i]
            if kind == DROPOUT:
                r = disable(cs, k, R_DROPOUT)
                if r >= 0:
                    for i in range(n):
                        cs.events[r, 3 + i] = cp.fault_mask[f, i]


@kernel
def check_limits(cs, cp, k: int, q, q_ref, has_ref: bool) -> None:
    """Following error |q_d − q| against the fatal and warning levels (and its running maximum, NaN sticking as in
    np.maximum), the reading against the soft limits; a fatal error or a violation disables the amplifiers."""
    n = len(q)
    if has_ref:
        fatal = False
        for i in range(n):
            fe = abs(q_ref[i] - q[i])
            mf = cs.max_following[i]
            if fe != fe or mf != mf:
                cs.max_following[i] = math.nan
            elif fe > mf:
                cs.max_following[i] = fe
            if fe > cp.fatal[i]:
                fatal = True
        if fatal:
            r = disable(cs, k, R_FATAL)
            if r >= 0:
                for i in range(n):
                    fe = abs(q_ref[i] - q[i])
                    cs.events[r, 3 + i] = 1.0 if fe > cp.fatal[i] else 0.0
                    cs.events[r, 3 + n + i] = fe
        for i in range(n):
            fe = abs(q_ref[i] - q[i])
            if fe > cp.warning[i] and cs.warned[i] == 0.0:
                cs.warned[i] = 1.0
                r = emit(cs, k, EV_WARNING, i)
                if r >= 0:
                    cs.events[r, 3 + n] = fe
    soft = False
    for i in range(n):
        if q[i] < cp.soft_min[i] or q[i] > cp.soft_max[i]:
            soft = True
    if soft:
        r = disable(cs, k, R_SOFT)
        if r >= 0:
            for i in range(n):
                cs.events[r, 3 + i] = 1.0 if q[i] < cp.soft_min[i] or q[i] > cp.soft_max[i] else 0.0
                cs.events[r, 3 + n + i] = q[i]


@kernel
def cabinet_read(cs, cp, k: int, q, q_ref, has_ref: bool, zb) -> None:
    """Checkpoint ``read`` of tick k (module doc): q is changed in place to what the encoders report."""
    if cp.fault_count > 0:
        encoder_faults(cs, cp, k, q, zb)
    for i in range(len(q)):
        cs.last_reading[i] = q[i]
    cs.counters[C_HAS_LAST] = 1
    check_limits(cs, cp, k, q, q_ref, has_ref)


@kernel
def accept_command(cs, cp, k: int, u, has_u: bool) -> None:
    """Validate the command of tick k: hold the last valid one while none comes (watchdog), reject non-finite
    ones (a fault: they are never integrated)."""
    n = len(cs.last_command)
    if not has_u:
        cs.counters[C_MISSING] = cs.counters[C_MISSING] + 1
        missing = cs.counters[C_MISSING]
        if missing == 1:
            emit(cs, k, EV_MISSING, 0.0)
        if cp.watchdog > 0 and missing >= cp.watchdog:
            r = disable(cs, k, R_WATCHDOG)
            if r >= 0:
                cs.events[r, 3 + n] = missing
    elif not all_finite(u):
        r = emit(cs, k, EV_REJECTED, 0.0)
        if r >= 0:
            for i in range(n):
                cs.events[r, 3 + n + i] = u[i]
        disable(cs, k, R_INVALID)
    else:
        if cs.counters[C_MISSING] > 0:
            emit(cs, k, EV_RESUMED, cs.counters[C_MISSING])
        cs.counters[C_MISSING] = 0
        for i in range(n):
            cs.last_command[i] = u[i]


@kernel
def delay_line(cs, extra: int) -> None:
    """u_out ← u_out ``extra`` ticks ago (zeros until the line has filled; an injected command delay)."""
    n = len(cs.u_out)
    length = cs.counters[C_DELAYED]
    if extra == 0 and length == 0:
        return
    depth = cs.delayed.shape[0]
    if length == depth:                     # full: drop the oldest
        for j in range(depth - 1):
            for i in range(n):
                cs.delayed[j, i] = cs.delayed[j + 1, i]
        length = depth - 1
    for i in range(n):
        cs.delayed[length, i] = cs.u_out[i]
    length = length + 1
    while length > extra + 1:               # keep the newest extra + 1
        for j in range(length - 1):
            for i in range(n):
                cs.delayed[j, i] = cs.delayed[j + 1, i]
        length = length - 1
    cs.counters[C_DELAYED] = length
    for i in range(n):
        cs.u_out[i] = cs.delayed[0, i] if length > extra else 0.0


@kernel
def dac(x: float, cp) -> float:
    """The DAC's output for command ``x``: saturation at ±full scale, then quantization to its LSB."""
    if cp.dac_mode == 0:
        return x
    x = clip(x, -cp.dac_full_scale, cp.dac_full_scale)
    if cp.dac_mode == 2:
        x = clip(rint(x / cp.dac_lsb), cp.dac_lo, cp.dac_hi) * cp.dac_lsb
    return x


@kernel
def cabinet_drive(cs, cp, k: int, u, has_u: bool) -> None:
    """Checkpoint ``drive`` of tick k (module doc): ``cs.u_out`` and ``cs.drive`` ← what the amplifiers get."""
    n = len(cs.u_out)
    accept_command(cs, cp, k, u, has_u)
    for i in range(n):
        cs.u_out[i] = cs.last_command[i]
        cs.drive.efficiency[i] = 1.0
        cs.drive.load[i] = 0.0
    extra = 0
    for f in range(cp.fault_count):
        if fault_active(cs, cp, k, f):
            kind = cp.fault_kind[f]
            if kind == DELAY and int(cp.fault_value[f]) > extra:
                extra = int(cp.fault_value[f])
            for i in range(n):
                if cp.fault_mask[f, i] != 0.0:
                    if kind == EFFICIENCY:
                        cs.drive.efficiency[i] = cp.fault_value[f]
                    elif kind == LOAD:
                        cs.drive.load[i] = cs.drive.load[i] + cp.fault_value[f]
    delay_line(cs, extra)
    for i in range(n):
        cs.u_out[i] = dac(cs.u_out[i], cp)
    enabled = cs.counters[C_ENABLED] != 0
    cs.drive.flags[0] = 1.0 if enabled else 0.0
    cs.drive.flags[1] = 1.0 if (not enabled and cp.brake) else 0.0
    for i in range(n):
        cs.drive.damping[i] = cp.brake_damping[i]
        if not enabled:
            cs.u_out[i] = 0.0


@kernel
def cabinet_estop(cs, k: int) -> None:
    emit(cs, k, EV_ESTOP, 0.0)
    disable(cs, k, R_ESTOP)


@kernel
def cabinet_enable(cs, cp, k: int) -> bool:
    """Re-enable the amplifiers; refused while an encoder dropout is active."""
    refused = False
    for f in range(cp.fault_count):
        if fault_active(cs, cp, k, f) and cp.fault_kind[f] == DROPOUT:
            refused = True
    if refused:
        emit(cs, k, EV_REFUSED, 0.0)
        return False
    cs.counters[C_ENABLED] = 1
    cs.counters[C_TRIP] = 0
    cs.counters[C_MISSING] = 0
    for i in range(len(cs.warned)):
        cs.warned[i] = 0.0
    emit(cs, k, EV_ENABLED, 0.0)
    return True


@kernel
def cabinet_trigger(cs, f: int, k: int) -> None:
    """Start fault ``f`` now (a scheduled one may be started early, a running one is left alone)."""
    if cs.started[f] < 0 or cs.started[f] > k:
        cs.started[f] = k
        cs.announced[f] = 0


@kernel
def read_entry(cs, cp, k: int, q, q_ref, has_ref: bool, zb) -> None:
    cabinet_read(cs[0], cp[0], k, q, q_ref, has_ref, zb)


@kernel
def drive_entry(cs, cp, k: int, u, has_u: bool) -> None:
    cabinet_drive(cs[0], cp[0], k, u, has_u)


@kernel
def estop_entry(cs, k: int) -> None:
    cabinet_estop(cs[0], k)


@kernel
def enable_entry(cs, cp, k: int) -> bool:
    return cabinet_enable(cs[0], cp[0], k)


@kernel
def trigger_entry(cs, f: int, k: int) -> None:
    cabinet_trigger(cs[0], f, k)


#: the cabinet's kernels for Python (struct handles, :meth:`~parasync_core.structs.Struct.handle`)
ENTRIES = {'read': read_entry, 'drive': drive_entry, 'estop': estop_entry, 'enable': enable_entry,
           'trigger': trigger_entry}


# --- the cabinet as an object (the plant node; tests) --------------------------------------------------------

class Cabinet:
    """Safety supervision and fault injection of one plant, tick by tick (see the module doc).

    ``engine`` runs the kernels (:mod:`parasync_core.kernels`); ``events`` are the formatted events so far.
    """

    def __init__(self, params: SafetyParams, n: int, servo_period: float, encoder_lsb: float = 0.0,
                 engine: str = 'numpy') -> None:
        from .. import kernels
        self.p = params
        self.n = n
        self.ts = servo_period
        self.engine = engine
        self.params = cabinet_params(params, n, servo_period, encoder_lsb)
        self.struct = new_state(self.params, n)
        self.state = self.struct.view
        self.drive_struct = self.struct.field('drive')
        self.cs, self.cp = self.struct.handle(engine), self.params.handle(engine)
        self.k = kernels.build(engine, ENTRIES, {}, 'cabinet')
        self.events: list[dict] = []
        self._no_ref = np.zeros(n)
        self._no_burst = np.zeros(n)

    @property
    def enabled(self) -> bool:
        return bool(self.state.counters[C_ENABLED])

    @property
    def trip(self) -> str | None:
        return REASONS[self.state.counters[C_TRIP]] or None

    @property
    def missing(self) -> int:
        return int(self.state.counters[C_MISSING])

    @property
    def warning(self) -> np.ndarray:
        return self.state.warned != 0.0

    @property
    def max_following(self) -> np.ndarray:
        return self.state.max_following.copy()

    def read(self, k: int, q, q_ref=None, burst=None) -> np.ndarray:
        """What the encoders report at tick k (a new array); ``burst``: this tick's normals of noise bursts."""
        q = np.array(q, dtype=float)
        has_ref = q_ref is not None
        ref = np.asarray(q_ref, dtype=float) if has_ref else self._no_ref
        self.k['read'](self.cs, self.cp, k, q, ref, has_ref,
                       self._no_burst if burst is None else np.asarray(burst, dtype=float))
        self.collect()
        return q

    def drive(self, k: int, command) -> tuple[np.ndarray, Struct]:
        """The command the amplifiers get for tick k (a copy) and how they act (the cabinet's Drive struct, valid
        until the next call)."""
        has_u = command is not None
        u = np.asarray(command, dtype=float) if has_u else self._no_ref
        self.k['drive'](self.cs, self.cp, k, u, has_u)
        self.collect()
        return self.state.u_out.copy(), self.drive_struct

    def fault_index(self, name: str) -> int:
        names = [f.name for f in self.p.faults]
        if name not in names:
            raise KeyError(f'no fault named {name!r} (configured: {names})')
        return names.index(name)

    def trigger(self, name: str, k: int) -> None:
        self.k['trigger'](self.cs, self.fault_index(name), k)

    def estop(self, k: int) -> None:
        self.k['estop'](self.cs, k)
        self.collect()

    def enable(self, k: int) -> bool:
        ok = bool(self.k['enable'](self.cs, self.cp, k))
        self.collect()
        return ok

    def collect(self) -> None:
        """Format the event rows written since the last call and empty the buffer."""
        counters = self.state.counters
        rows = int(counters[C_EVENTS])
        if rows:
            if counters[C_OVERFLOW]:
                raise RuntimeError('the cabinet event buffer overflowed')
            self.events.extend(format_events(self.state.events[:rows], self))
            counters[C_EVENTS] = 0

    def status(self) -> dict:
        """Amplifier state and supervision counters (for diagnostics and the run's summary)."""
        active = [f.name for i, f in enumerate(self.p.faults)
                  if self.state.announced[i] & 1 and not self.state.announced[i] & 2]
        return {'enabled': self.enabled, 'trip': self.trip, 'missing_commands': self.missing,
                'max_following_error': self.state.max_following.tolist(), 'active_faults': sorted(active)}


def format_events(rows: np.ndarray, cab: Cabinet) -> list[dict]:
    """The events of event rows (see the row layout above)."""
    n, out = cab.n, []
    for row in rows:
        k, code, arg = int(row[0]), int(row[1]), row[2]
        a, b = row[3:3 + n], row[3 + n:3 + 2 * n]
        motors = [i + 1 for i in range(n) if a[i] != 0.0]
        e = {'tick': k, 't': k * cab.ts}
        if code in (EV_INJECTED, EV_CLEARED):
            f = cab.p.faults[int(arg)]
            e['event'] = 'fault_injected' if code == EV_INJECTED else 'fault_cleared'
            e.update(fault=f.name, kind=f.kind)
            if code == EV_INJECTED:
                e.update(motors=list(f.motors), value=f.value)
        elif code == EV_DISABLED:
            reason = int(arg)
            e.update(event='amplifiers_disabled', reason=REASONS[reason], mode=cab.p.disabled)
            if reason in (R_FATAL, R_SOFT):
                values = [float(b[i - 1]) for i in motors]
                e.update(motors=motors, **{('error' if reason == R_FATAL else 'position'): values})
            elif reason == R_DROPOUT:
                e.update(motors=motors)
            elif reason == R_WATCHDOG:
                e.update(missing_ticks=int(b[0]))
        elif code == EV_WARNING:
            e.update(event='following_error_warning', motor=int(arg) + 1, error=float(b[0]))
        elif code == EV_REJECTED:
            e.update(event='command_rejected', reason='not finite', command=[repr(float(c)) for c in b])
        elif code == EV_RESUMED:
            e.update(event='command_resumed', missing_ticks=int(arg))
        else:
            e['event'] = {EV_MISSING: 'command_missing', EV_ESTOP: 'estop', EV_ENABLED: 'amplifiers_enabled',
                          EV_REFUSED: 'enable_refused'}[code]
            if code == EV_REFUSED:
                e['reason'] = 'encoder dropout active'
        out.append(e)
    return out


def first_stop(events: list[dict]) -> str | None:
    """One line on the first time the cabinet disabled the amplifiers (a trip or an e-stop), or None if they
    stayed enabled throughout: what a run's exit status reports (``EXIT_CABINET_STOPPED``)."""
    for e in events:
        if e.get('event') == 'amplifiers_disabled':
            motors = e.get('motors')
            return (f"amplifiers disabled at tick {e['tick']} (t = {e['t']:.4f} s): {e.get('reason') or 'unknown'}"
                    + (f", motor{'s' if len(motors) > 1 else ''} {', '.join(map(str, motors))}" if motors else ''))
    return None
