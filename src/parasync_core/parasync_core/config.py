"""Run configuration: ROS 2 parameter YAML files → frozen dataclasses.

The files are real ``--params-file`` files: one ``<node>: ros__parameters:`` section per node plus a
``/**: ros__parameters:`` section shared by all nodes (servo period, duration, trajectory). Several files are
merged in order, later values overriding earlier ones, as ``ros2 run … --params-file a --params-file b`` does.
Nested keys are flattened with dots exactly as rclpy names them (``gains.sc_dc.lambda_p``), so the in-process
runner and the nodes read the same flat names through the same builders below: same file, same numbers.

Every key is checked: an unknown key, a wrong type or a wrong length is a :class:`ConfigError` naming the file,
node and key.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .control import compensation as comp
from .control import errors as err
from .control import feedback as fb
from .control.controller import Controller
from .cabinet import FAULT_KINDS, Fault, SafetyParams
from .plant import PlantParams
from .tapmp.dynamics import MODELS, TapmpParams
from .trajectory import CircleSine

NODES = ('plant', 'controller', 'trajectory', 'recorder')
SHARED = '/**'


class ConfigError(ValueError):
    """A configuration value that cannot be used; the message names file, node and key."""


@dataclass(frozen=True)
class Flat:
    """The flattened parameters of one node, with the file each value came from."""

    node: str
    values: dict[str, Any]
    origin: dict[str, str] = field(default_factory=dict)

    def where(self, key: str) -> str:
        return f"{self.origin.get(key, '<defaults>')}: {self.node}.{key}"


def flatten(d: dict, prefix: str = '') -> dict[str, Any]:
    """{'a': {'b': 1}} → {'a.b': 1}."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        name = f'{prefix}{k}'
        if isinstance(v, dict):
            out.update(flatten(v, name + '.'))
        else:
            out[name] = v
    return out


def load_param_files(paths: list[str | Path]) -> dict[str, Flat]:
    """Merge parameter files into one :class:`Flat` per node (shared ``/**`` values included)."""
    merged = {n: Flat(n, {}, {}) for n in NODES}
    for path in paths:
        try:
            doc = yaml.safe_load(Path(path).read_text()) or {}
        except yaml.YAMLError as exc:
            raise ConfigError(f'{path}: not valid YAML: {exc}') from None
        if not isinstance(doc, dict):
            raise ConfigError(f'{path}: expected a mapping of node names, got {type(doc).__name__}')
        for node, section in doc.items():
            targets = NODES if node == SHARED else (node,)
            if node != SHARED and node not in NODES:
                raise ConfigError(f'{path}: unknown node section {node!r} (expected one of {NODES} or /**)')
            if not isinstance(section, dict) or set(section) != {'ros__parameters'}:
                raise ConfigError(f"{path}: {node}: expected exactly one key 'ros__parameters'")
            body = section['ros__parameters'] or {}
            if not isinstance(body, dict):
                raise ConfigError(f"{path}: {node}: 'ros__parameters' must be a mapping of parameter names")
            for key, value in flatten(body).items():
                for t in targets:
                    merged[t].values[key] = value
                    merged[t].origin[key] = str(path)
    return merged


class Reader:
    """Typed access to a :class:`Flat` that remembers which keys were used (to reject unknown ones)."""

    def __init__(self, flat: Flat, ignore_prefixes: tuple[str, ...] = ()):
        self.flat = flat
        self.used: set[str] = set()
        self.ignore = ignore_prefixes

    def get(self, key: str, default: Any = None, kind: type = float) -> Any:
        self.used.add(key)
        if key not in self.flat.values:
            if default is None:
                raise ConfigError(f'{self.flat.where(key)}: required parameter is missing')
            return default
        v = self.flat.values[key]
        try:
            if kind is bool:
                if not isinstance(v, bool):
                    raise TypeError
                return v
            if kind is str:
                if not isinstance(v, str):
                    raise TypeError
                return v
            if kind is int:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or (
                        isinstance(v, float) and not v.is_integer()):
                    raise TypeError
                return int(v)
            if isinstance(v, bool):
                raise TypeError
            if not np.isfinite(float(v)):
                raise ValueError
            return float(v)
        except (TypeError, ValueError):
            what = 'a finite number' if kind is float else kind.__name__
            raise ConfigError(f'{self.flat.where(key)}: expected {what}, got {v!r}') from None

    def vector(self, key: str, n: int, default: Any = None, positive: bool = False,
               finite: bool = True) -> np.ndarray:
        self.used.add(key)
        v = self.flat.values.get(key, default)
        if v is None:
            raise ConfigError(f'{self.flat.where(key)}: required parameter is missing')
        arr = np.broadcast_to(np.asarray(v, dtype=object), (n,)) if np.isscalar(v) else np.asarray(v, dtype=object)
        if arr.shape != (n,) or any(isinstance(a, (bool, str)) or not isinstance(a, (int, float)) for a in arr):
            raise ConfigError(f'{self.flat.where(key)}: expected {n} numbers, got {v!r}')
        arr = arr.astype(float)
        if positive and not np.all(arr > 0):
            raise ConfigError(f'{self.flat.where(key)}: every value must be > 0, got {v!r}')
        if finite and not np.all(np.isfinite(arr)):
            raise ConfigError(f'{self.flat.where(key)}: every value must be finite, got {v!r}')
        return arr

    def require(self, key: str, ok: bool, expected: str, value: Any) -> None:
        """Refuse ``value`` of ``key`` unless ``ok``, naming file, node and key and what was expected."""
        if not ok:
            raise ConfigError(f'{self.flat.where(key)}: expected {expected}, got {value!r}')

    def check_unknown(self) -> None:
        for key in self.flat.values:
            if key not in self.used and not key.startswith(self.ignore):
                raise ConfigError(f'{self.flat.where(key)}: unknown parameter')


# Keys the numerics do not use: rclpy's use_sim_time and the graph.* keys only the nodes read (handshake,
# progress); the in-process runner reads the same files and skips them. ``scenario`` is a label (the plant
# reports it in run_info, the report groups runs by it).
SHARED_KEYS_IGNORED_BY_NODES = ('use_sim_time', 'graph.', 'scenario')
#: The shared ``platform`` key: which rig the files describe, and its number of joints.
PLATFORMS = {'tapmp': 3, 'par4': 4}


def platform_of(r: Reader) -> str:
    """The shared ``platform`` key (default 'tapmp'): 'par4' hands the builders on to parasync_core.par4.params."""
    p = r.get('platform', 'tapmp', str)
    r.require('platform', p in PLATFORMS, f'one of {tuple(PLATFORMS)}', p)
    return p


def servo_period(r: Reader) -> float:
    ts = r.get('servo_period', 1e-4)
    r.require('servo_period', np.isfinite(ts) and ts > 0, 'a finite number > 0 [s]', ts)
    return ts


def duration(r: Reader) -> float:
    d = r.get('duration', 2.5)
    r.require('duration', np.isfinite(d) and d > 0, 'a finite number > 0 [s]', d)
    return d


def trajectory_from(r: Reader) -> CircleSine:
    """The shared ``trajectory.*`` keys (all nodes see them through ``/**``)."""
    d = CircleSine()
    center = r.vector('trajectory.center', 2, d.center)
    return CircleSine(
        center=(float(center[0]), float(center[1])),
        radius=r.get('trajectory.radius', d.radius),
        frequency=r.get('trajectory.frequency', d.frequency),
        circle_phase=np.deg2rad(r.get('trajectory.circle_phase_deg', 0.0)),
        b_amplitude=np.deg2rad(r.get('trajectory.b_amplitude_deg', 5.0)),
        b_frequency=r.get('trajectory.b_frequency', d.b_frequency),
        b_phase=np.deg2rad(r.get('trajectory.b_phase_deg', 0.0)),
    )


def body_from(r: Reader, prefix: str) -> TapmpParams:
    d = TapmpParams()
    return TapmpParams(*(r.get(f'{prefix}.{k}', getattr(d, k)) for k in ('mp', 'm1', 'm2', 'm3', 'Iy', 'L1', 'g')))


def model_form(r: Reader, key: str, default: str) -> str:
    form = r.get(key, default, str)
    if form not in MODELS:
        raise ConfigError(f'{r.flat.where(key)}: expected one of {MODELS}, got {form!r}')
    return form


def faults_from(r: Reader, n: int) -> tuple[Fault, ...]:
    """``faults.names: [a, b]`` and ``faults.<name>.{kind, start, duration, motors, value}`` (parameter files
    hold no lists of mappings, hence the names list). No ``start``: the fault waits for its service call."""
    names = r.flat.values.get('faults.names', [])
    r.used.add('faults.names')
    if not isinstance(names, (list, tuple)) or not all(isinstance(x, str) for x in names):
        raise ConfigError(f"{r.flat.where('faults.names')}: expected a list of fault names, got {names!r}")
    out = []
    for name in names:
        key = f'faults.{name}.'
        kind = r.get(key + 'kind', None, str)
        r.require(key + 'kind', kind in FAULT_KINDS, f'one of {FAULT_KINDS}', kind)
        motors = r.flat.values.get(key + 'motors', [])
        r.used.add(key + 'motors')
        r.require(key + 'motors', isinstance(motors, (list, tuple)) and all(
            isinstance(m, int) and not isinstance(m, bool) and 1 <= m <= n for m in motors),
            f'motor numbers 1…{n}', motors)
        f = Fault(name, kind, r.get(key + 'start', np.inf), r.get(key + 'duration', np.inf), tuple(motors),
                  r.get(key + 'value', 0.0))
        r.require(key + 'start', f.start >= 0, 'a time ≥ 0 [s]', f.start)
        r.require(key + 'duration', f.duration > 0, 'a duration > 0 [s]', f.duration)
        out.append(f)
    return tuple(out)


def safety_from(r: Reader, n: int) -> SafetyParams:
    """``safety.*`` and ``dac.*`` keys (all optional: the defaults check nothing)."""
    d = SafetyParams()
    # the defaults are the same for every motor: broadcast the first one to any number of joints
    vec = lambda key, default: tuple(r.vector(key, n, default[0], finite=False))  # noqa: E731
    p = SafetyParams(
        following_warning=vec('safety.following_warning', d.following_warning),
        following_fatal=vec('safety.following_fatal', d.following_fatal),
        soft_min=vec('safety.soft_min', d.soft_min), soft_max=vec('safety.soft_max', d.soft_max),
        watchdog_ticks=r.get('safety.watchdog_ticks', d.watchdog_ticks, int),
        command_wait=r.get('safety.command_wait', d.command_wait),
        disabled=r.get('safety.disabled', d.disabled, str),
        brake_damping=tuple(r.vector('safety.brake_damping', n, d.brake_damping)),
        dac_bits=r.get('dac.bits', d.dac_bits, int),
        dac_full_scale=r.get('dac.full_scale', d.dac_full_scale),
        faults=faults_from(r, n))
    r.require('safety.watchdog_ticks', p.watchdog_ticks >= 0, 'an integer ≥ 0 (0: off)', p.watchdog_ticks)
    r.require('safety.command_wait', p.command_wait > 0, 'a time > 0 [s]', p.command_wait)
    r.require('safety.disabled', p.disabled in ('coast', 'brake'), "'coast' or 'brake'", p.disabled)
    r.require('safety.brake_damping', all(c >= 0 for c in p.brake_damping), 'values ≥ 0 [N·s/m]', p.brake_damping)
    r.require('dac.bits', 0 <= p.dac_bits <= 32, 'an integer 0…32 (0: no quantization)', p.dac_bits)
    r.require('dac.full_scale', p.dac_full_scale > 0, 'a value > 0 [command units]', p.dac_full_scale)
    for lo, hi in (('following_warning', 'following_fatal'),):
        r.require(f'safety.{lo}', all(v > 0 for v in getattr(p, lo)), 'values > 0 [m]', getattr(p, lo))
        r.require(f'safety.{hi}', all(v > 0 for v in getattr(p, hi)), 'values > 0 [m]', getattr(p, hi))
    r.require('safety.soft_max', all(a < b for a, b in zip(p.soft_min, p.soft_max)), 'soft_max > soft_min',
              p.soft_max)
    return p


@dataclass(frozen=True)
class PlantSetup:
    """Everything the plant node / runner needs: physics, seed, start, run length."""

    params: PlantParams
    seed: int
    start: str
    duration: float
    trajectory: CircleSine
    safety: SafetyParams = SafetyParams()
    scenario: str = ''      # the shared ``scenario`` label (e.g. the case study), reported in run_info
    engine: str = 'numpy'   # the plant node's per-tick transition: numpy (plant.transition) | numba (fast/)

    @property
    def ticks(self) -> int:
        return int(round(self.duration / self.params.servo_period))


def plant_from(flat: Flat) -> PlantSetup:
    r = Reader(flat, SHARED_KEYS_IGNORED_BY_NODES)
    scenario = r.get('scenario', '', str)
    engine = r.get('engine', 'numpy', str)
    if engine not in ('numpy', 'numba'):
        raise ConfigError(f"{flat.where('engine')}: expected 'numpy' or 'numba', got {engine!r}")
    if platform_of(r) == 'par4':
        if engine != 'numpy':
            raise ConfigError(f"{flat.where('engine')}: the numba plant covers the TAPMP only; "
                              "platform par4 needs engine: numpy")
        from .par4.params import plant_from as par4_plant
        return par4_plant(r, scenario)
    inf3 = [np.inf] * 3
    params = PlantParams(
        body=body_from(r, 'body'),
        model=model_form(r, 'model', 'exact'),
        servo_period=servo_period(r),
        substeps=r.get('substeps', 1, int),
        viscous=tuple(r.vector('viscous', 3, 0.0)),
        coulomb=tuple(r.vector('coulomb', 3, 0.0)),
        coulomb_velocity=r.get('coulomb_velocity', 1e-4),
        force_limit=tuple(r.vector('force_limit', 3, inf3, positive=True, finite=False)),
        force_per_command_unit=r.get('force_per_command_unit', 1.0),
        encoder_lsb=r.get('encoder_lsb', 0.0),
        noise_std=r.get('noise_std', 0.0),
        command_delay=r.get('command_delay', 0, int),
    )
    start = r.get('start', 'on_trajectory', str)
    if start not in ('on_trajectory', 'at_rest'):
        raise ConfigError(f"{flat.where('start')}: expected 'on_trajectory' or 'at_rest', got {start!r}")
    r.require('substeps', params.substeps >= 1, 'an integer ≥ 1', params.substeps)
    r.require('command_delay', params.command_delay >= 0, 'an integer ≥ 0', params.command_delay)
    for key in ('coulomb_velocity', 'force_per_command_unit'):
        r.require(key, getattr(params, key) > 0, 'a number > 0', getattr(params, key))
    for key in ('encoder_lsb', 'noise_std'):
        r.require(key, np.isfinite(getattr(params, key)) and getattr(params, key) >= 0, 'a finite number ≥ 0',
                  getattr(params, key))
    for key in ('viscous', 'coulomb'):
        v = np.asarray(getattr(params, key))
        r.require(key, bool(np.all(np.isfinite(v)) and np.all(v >= 0)), 'finite numbers ≥ 0', getattr(params, key))
    setup = PlantSetup(params, r.get('seed', 0, int), start, duration(r), trajectory_from(r),
                       safety_from(r, params.n_joints), scenario, engine)
    r.check_unknown()
    return setup


@dataclass(frozen=True)
class ReferenceSetup:
    """What the trajectory node streams (and the in-process runner tracks): the task path and the cabinet's
    nominal geometry for the joint reference q_d = IK(x_d), with the streaming layout."""

    trajectory: CircleSine
    servo_period: float
    duration: float
    L1: float               # m, platform width the cabinet's inverse kinematics uses (eq. 2)
    chunk_points: int       # reference points per message
    lead_chunks: int        # chunks kept published ahead of the plant's clock
    platform: str = 'tapmp'
    geometry: Any = None    # the Par4's nominal geometry (parasync_core.par4.kinematics.Par4Geometry)

    @property
    def ticks(self) -> int:
        return int(round(self.duration / self.servo_period))


def reference_from(flat: Flat) -> ReferenceSetup:
    r = Reader(flat, SHARED_KEYS_IGNORED_BY_NODES)
    if platform_of(r) == 'par4':
        from .par4.params import reference_from as par4_reference
        setup = par4_reference(r)
        r.check_unknown()
        return setup
    setup = ReferenceSetup(trajectory_from(r), servo_period(r), duration(r), r.get('L1', 0.09),
                           r.get('chunk_points', 500, int), r.get('lead_chunks', 4, int))
    r.require('chunk_points', setup.chunk_points >= 1, 'an integer ≥ 1', setup.chunk_points)
    r.require('lead_chunks', setup.lead_chunks >= 1, 'an integer ≥ 1', setup.lead_chunks)
    r.require('L1', np.isfinite(setup.L1) and setup.L1 > 0, 'a finite number > 0 [m]', setup.L1)
    r.check_unknown()
    return setup


LAWS = ('apd_dc', 'sc_dc', 'pd', 'spd', 'spd_tde', 'sc_tde')


@dataclass(frozen=True)
class ControllerSetup:
    """The control law and its parts, built by :func:`build_controller`."""

    law: str
    servo_period: float
    parts: dict[str, Any]
    engine: str = 'numpy'   # the controller node's per-tick law: numpy (build_controller) | numba (fast/)

    @property
    def command_limit(self) -> list[float | None]:
        """The command limit per joint as JSON values (None: unlimited), for controller_info and the analysis."""
        return [float(v) if np.isfinite(v) else None for v in self.parts['command_limit']]


def _gains(r: Reader, law: str, n: int) -> dict[str, np.ndarray]:
    """The gains of ``law``: n finite values each, positive except K_T1 (eq. 38 allows switching it off)."""
    g = f'gains.{law}.'
    names = {'apd_dc': ('kp', 'kv', 'K_T1'), 'sc_dc': ('lambda_p', 'lambda_v', 'B', 'D', 'K_T'),
             'pd': ('kp', 'kd'), 'spd': ('kp', 'kd', 'beta'), 'spd_tde': ('kp_star', 'kd_star', 'beta_star', 'M_bar'),
             'sc_tde': ('lambda_p', 'lambda_v', 'B', 'D', 'M_bar')}[law]
    return {k: r.vector(g + k, n, positive=k != 'K_T1') for k in names}


def check_tapmp_tde(r: Reader, law: str, M_bar: np.ndarray, model: TapmpParams, form: str,
                    points: int = 64) -> float:
    """001 eq. 25 on the TAPMP at start-up: ‖I − M_q⁻¹ M̄‖₂ < 1 at ``points`` poses of one period of the path,
    M_q = J⁻ᵀ M J⁻¹ the motors' mass matrix of the controller's model. Returns the worst norm."""
    from .control.compensation import tde_condition
    from .tapmp.dynamics import joint_inertia
    trajectory = trajectory_from(r)
    t = np.linspace(0.0, 1.0 / max(min(trajectory.frequency, trajectory.b_frequency), 1e-12), points,
                    endpoint=False)
    worst = max(tde_condition(joint_inertia(x, model, form), M_bar) for x in trajectory.sample(t)[0])
    r.require(f'gains.{law}.M_bar', worst < 1.0,
              f'‖I − M⁻¹M̄‖ < 1 along the path (001 eq. 25); the model gives {worst:.3f}', M_bar.tolist())
    return worst


def controller_from(flat: Flat, n: int | None = None) -> ControllerSetup:
    r = Reader(flat, SHARED_KEYS_IGNORED_BY_NODES + ('gains.', 'trajectory.', 'duration'))
    platform = platform_of(r)
    n = n or PLATFORMS[platform]
    law = r.get('law', None, str)
    if law not in LAWS:
        raise ConfigError(f"{flat.where('law')}: expected one of {LAWS}, got {law!r}")
    engine = r.get('engine', 'numpy', str)
    if engine not in ('numpy', 'numba'):
        raise ConfigError(f"{flat.where('engine')}: expected 'numpy' or 'numba', got {engine!r}")
    if platform == 'par4' and engine != 'numpy':
        raise ConfigError(f"{flat.where('engine')}: the numba controller covers the TAPMP only; "
                          "platform par4 needs engine: numpy")
    parts = {'gains': _gains(r, law, n),
             'command_limit': r.vector('command_limit', n, [np.inf] * n, positive=True, finite=False)}
    if platform == 'par4':
        from .par4.params import controller_parts
        parts.update(controller_parts(r, law, parts['gains']))
    else:
        parts.update(model=body_from(r, 'model'), model_form=model_form(r, 'model_form', 'eq13'))
        if law in ('spd_tde', 'sc_tde'):
            parts['tde_condition'] = check_tapmp_tde(r, law, parts['gains']['M_bar'], parts['model'],
                                                     parts['model_form'])
    setup = ControllerSetup(law, servo_period(r), parts, engine)
    r.check_unknown()
    for key in flat.values:  # gains of other laws may sit in the file; those of this law must all be known
        if key.startswith(f'gains.{law}.') and key not in r.used:
            raise ConfigError(f'{flat.where(key)}: unknown parameter')
    return setup


def build_controller(setup: ControllerSetup) -> Controller:
    """Compose the law from shared parts — each paper's controller is a configuration of these."""
    g, p = setup.parts['gains'], setup.parts
    dyn_comp = lambda K: comp.TapmpDynamicsCompensation(K, p['model'], p['model_form'])  # noqa: E731
    if p.get('platform') == 'par4':
        from .par4.compensation import Par4DynamicsCompensation
        dyn_comp = lambda K: Par4DynamicsCompensation(K, p['model'])  # noqa: E731
    shaper, feedback, compensation = {
        'apd_dc': lambda: (err.TrackingError(), fb.PDFeedback(g['kp'], g['kv']), dyn_comp(g['K_T1'])),
        'sc_dc': lambda: (err.CouplingIntegralError(g['B']), fb.SyncFeedback(g['lambda_v'], g['lambda_p'], g['D']),
                          dyn_comp(g['K_T'])),
        'pd': lambda: (err.TrackingError(), fb.PDFeedback(g['kp'], g['kd']), comp.NoCompensation()),
        'spd': lambda: (err.CrossCoupledError(g['beta']), fb.PDFeedback(g['kp'], g['kd']), comp.NoCompensation()),
        'spd_tde': lambda: (err.CrossCoupledError(g['beta_star']),
                            fb.PDFeedback(g['M_bar'] * g['kp_star'], g['M_bar'] * g['kd_star']),
                            comp.TimeDelayEstimation(g['M_bar'])),
        'sc_tde': lambda: (err.CouplingIntegralError(g['B']), fb.SyncFeedback(g['lambda_v'], g['lambda_p'], g['D']),
                           comp.TimeDelayEstimation(g['M_bar'])),
    }[setup.law]()
    return Controller(shaper, feedback, compensation, p['command_limit'], setup.law)


@dataclass(frozen=True)
class RunConfig:
    """A whole experiment as the in-process runner sees it."""

    plant: PlantSetup
    controller: ControllerSetup
    reference: ReferenceSetup
    sources: tuple[str, ...]


def load_run(paths: list[str | Path]) -> RunConfig:
    flats = load_param_files(paths)
    plant = plant_from(flats['plant'])
    ctrl = controller_from(flats['controller'])
    ref = reference_from(flats['trajectory'])
    for node, ts in (('controller', ctrl.servo_period), ('trajectory', ref.servo_period)):
        if ts != plant.params.servo_period:
            raise ConfigError(f"{flats[node].where('servo_period')}: {ts} differs from the plant's servo period "
                              f"{plant.params.servo_period}")
    if ref.duration != plant.duration or ref.trajectory != plant.trajectory:
        raise ConfigError(f"{flats['trajectory'].where('duration')}: the trajectory node's duration/trajectory "
                          "differ from the plant's (set them once, in the shared /** section)")
    return RunConfig(plant, ctrl, ref, tuple(str(p) for p in paths))
