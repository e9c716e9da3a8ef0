"""Parameter files → Par4 dataclasses: the ``platform: par4`` branch of :mod:`parasync_core.config`.

Same :class:`~parasync_core.config.Reader` (every key checked, refusals name file, node and key), same setup
dataclasses, so the nodes and the in-process runner read a Par4 file exactly as a TAPMP one. Keys (SI):

shared ``/**``  ``platform: par4``, ``geometry.{L1, L2, r, d, h, hi, di}`` (Table 1), ``trajectory.{center,
                radius, angular_frequency, phase_deg, theta_deg}`` (:mod:`.trajectory`), ``scenario``
``plant``       ``body.*`` (:class:`.dynamics.Par4Body`), ``drive.*`` (:class:`.dynamics.Drive`), ``viscous``,
                ``coulomb`` [per joint, at the arm], ``coulomb_velocity``, ``command_delay`` [ticks per joint],
                ``substeps``, ``start``, ``seed``, ``safety.*``/``dac.*``/``faults.*`` (the cabinet)
``controller``  ``model.*``: the nominal body and drive the eq. 25 check uses (:func:`check_tde`)
"""
from __future__ import annotations

from dataclasses import fields

import numpy as np

from ..config import (PlantSetup, Reader, ReferenceSetup, duration, safety_from, servo_period)
from ..control.compensation import tde_condition
from . import dynamics as dyn
from . import kinematics as kin
from .plant import Par4PlantParams
from .trajectory import Par4Circle

N = kin.N_ARMS
#: laws whose compensation is time-delay estimation: eq. 25 is checked for these at start-up
TDE_LAWS = ('spd_tde', 'sc_tde')
#: poses per turn at which eq. 25 is checked along the path
CHECK_POINTS = 24


def geometry_from(r: Reader) -> kin.Par4Geometry:
    """``geometry.*`` (shared): lengths > 0 [m], Table 1 by default."""
    d = kin.Par4Geometry()
    lengths = {k: r.get(f'geometry.{k}', getattr(d, k)) for k in ('L1', 'L2', 'r', 'd', 'h')}
    for k, v in lengths.items():
        r.require(f'geometry.{k}', v > 0, 'a length > 0 [m]', v)
    offsets = {k: tuple(r.vector(f'geometry.{k}', N, list(getattr(d, k)), finite=True)) for k in ('hi', 'di')}
    for k, v in offsets.items():
        r.require(f'geometry.{k}', all(x >= 0 for x in v), 'lengths ≥ 0 [m]', list(v))
    return kin.Par4Geometry(**lengths, **offsets)


def trajectory_from(r: Reader) -> Par4Circle:
    """``trajectory.*`` (shared): the circle of :mod:`.trajectory`."""
    d = Par4Circle()
    center = r.vector('trajectory.center', 3, list(d.center), finite=True)
    c = Par4Circle(center=tuple(float(v) for v in center), radius=r.get('trajectory.radius', d.radius),
                   angular_frequency=r.get('trajectory.angular_frequency', d.angular_frequency),
                   phase=np.deg2rad(r.get('trajectory.phase_deg', 0.0)),
                   theta=np.deg2rad(r.get('trajectory.theta_deg', 0.0)))
    r.require('trajectory.radius', c.radius >= 0, 'a radius ≥ 0 [m]', c.radius)
    return c


def _dataclass_from(r: Reader, cls: type, prefix: str, nonneg: bool = True):
    """An instance of ``cls`` from ``<prefix>.<field>`` keys (defaults: the class defaults), each ≥ 0."""
    d = cls()
    values = {f.name: r.get(f'{prefix}.{f.name}', getattr(d, f.name)) for f in fields(cls)}
    for k, v in values.items():
        r.require(f'{prefix}.{k}', not nonneg or v >= 0, 'a finite number ≥ 0', v)
    return cls(**values)


def body_from(r: Reader, prefix: str) -> dyn.Par4Body:
    body = _dataclass_from(r, dyn.Par4Body, prefix)
    r.require(f'{prefix}.elbow_fraction', body.elbow_fraction <= 1, 'a fraction 0…1', body.elbow_fraction)
    return body


def drive_from(r: Reader, prefix: str) -> dyn.Drive:
    drive = _dataclass_from(r, dyn.Drive, prefix)
    for k in ('gear_ratio', 'torque_per_volt', 'torque_limit', 'counts_per_rev'):
        r.require(f'{prefix}.{k}', getattr(drive, k) > 0, 'a number > 0', getattr(drive, k))
    return drive


def check_workspace(r: Reader, trajectory: Par4Circle, geom: kin.Par4Geometry) -> None:
    """The whole circle must be reachable: IK finite at every pose (eq. 3's root real)."""
    t = np.linspace(0.0, 2 * np.pi / max(trajectory.angular_frequency, 1e-12), CHECK_POINTS, endpoint=False)
    q = kin.inverse(trajectory.sample(t)[0], geom)
    r.require('trajectory.center', bool(np.all(np.isfinite(q))), 'a circle inside the workspace (IK defined)',
              list(trajectory.center))


def plant_from(r: Reader, scenario: str) -> PlantSetup:
    """The ``plant`` node's Par4 parameters (``r`` has read ``platform``)."""
    geom = geometry_from(r)
    delay = r.vector('command_delay', N, 0, finite=True)
    r.require('command_delay', bool(np.all((delay >= 0) & (delay == np.round(delay)))), 'integers ≥ 0 [ticks]',
              delay.tolist())
    params = Par4PlantParams(
        geometry=geom, body=body_from(r, 'body'), drive=drive_from(r, 'drive'), servo_period=servo_period(r),
        substeps=r.get('substeps', 2, int), viscous=tuple(r.vector('viscous', N, 0.0, finite=True)),
        coulomb=tuple(r.vector('coulomb', N, 0.0, finite=True)),
        coulomb_velocity=r.get('coulomb_velocity', 0.05), command_delay=tuple(int(d) for d in delay))
    r.require('substeps', params.substeps >= 1, 'an integer ≥ 1', params.substeps)
    r.require('coulomb_velocity', params.coulomb_velocity > 0, 'a number > 0 [rad/s]', params.coulomb_velocity)
    for key in ('viscous', 'coulomb'):
        r.require(key, all(v >= 0 for v in getattr(params, key)), 'finite numbers ≥ 0', list(getattr(params, key)))
    start = r.get('start', 'on_trajectory', str)
    r.require('start', start in ('on_trajectory', 'at_rest'), "'on_trajectory' or 'at_rest'", start)
    trajectory = trajectory_from(r)
    check_workspace(r, trajectory, geom)
    setup = PlantSetup(params, r.get('seed', 0, int), start, duration(r), trajectory, safety_from(r, N),
                       scenario=scenario)
    r.check_unknown()
    return setup


def reference_from(r: Reader) -> ReferenceSetup:
    """The ``trajectory`` node's Par4 parameters: the circle and the nominal geometry of q_d = IK(P_d)."""
    geom = geometry_from(r)
    trajectory = trajectory_from(r)
    check_workspace(r, trajectory, geom)
    setup = ReferenceSetup(trajectory, servo_period(r), duration(r), geom.L1, r.get('chunk_points', 200, int),
                           r.get('lead_chunks', 4, int), platform='par4', geometry=geom)
    r.require('chunk_points', setup.chunk_points >= 1, 'an integer ≥ 1', setup.chunk_points)
    r.require('lead_chunks', setup.lead_chunks >= 1, 'an integer ≥ 1', setup.lead_chunks)
    return setup


def check_tde(r: Reader, law: str, M_bar: np.ndarray, model: dyn.Par4Model, trajectory: Par4Circle) -> float:
    """001 eq. 25 at start-up: ‖I − M⁻¹ M̄‖₂ < 1 at every checked pose of the path, M from the nominal model in
    command units (:meth:`.dynamics.Par4Model.command_mass_matrix`). Returns the worst norm."""
    t = np.linspace(0.0, 2 * np.pi / max(trajectory.angular_frequency, 1e-12), CHECK_POINTS, endpoint=False)
    worst = max(tde_condition(model.command_mass_matrix(P), M_bar) for P in trajectory.sample(t)[0])
    r.require(f'gains.{law}.M_bar', worst < 1.0,
              f'‖I − M⁻¹M̄‖ < 1 along the path (001 eq. 25); the nominal model gives {worst:.3f}', M_bar.tolist())
    return worst


def controller_parts(r: Reader, law: str, gains: dict[str, np.ndarray]) -> dict:
    """The Par4 entries of ``ControllerSetup.parts``: the nominal model and, for TDE laws, the eq. 25 norm."""
    model = dyn.Par4Model(geometry_from(r), body_from(r, 'model.body'), drive_from(r, 'model.drive'))
    parts = {'platform': 'par4', 'model': model}
    if law in TDE_LAWS:
        parts['tde_condition'] = check_tde(r, law, gains['M_bar'], model, trajectory_from(r))
    return parts
