"""What each parameter means, for the nodes' parameter descriptors (``ros2 param describe``) and the docs.

The validation itself lives in ``config.py``; this table only says what a key is, in which unit, and whether it
may change while a run is going (only the active law's gains may: they are applied from the next tick on and
recorded as an event).
"""
from __future__ import annotations

import fnmatch

DESCRIPTIONS: dict[str, str] = {
    'servo_period': 'servo period Ts [s] (PMAC: 1e-4)',
    'duration': 'length of the run [s]',
    'platform': 'the rig the files describe: tapmp (000) | par4 (001)',
    'scenario': 'label of the run (e.g. the case study), reported in run_info; the report groups runs by it',
    'trajectory.center': 'circle centre [m]: (X, Z) on the TAPMP, (X, Y, Z) on the Par4',
    'trajectory.angular_frequency': 'Par4 circle angular frequency ω [rad/s] (001: 0.2π)',
    'trajectory.phase_deg': 'Par4 circle start angle φ [deg]; X = cX + r cos(ωt + φ), Y = cY + r sin(ωt + φ)',
    'trajectory.theta_deg': 'Par4 platform angle θ along the circle [deg]',
    'geometry.L1': 'Par4 active arm length [m] (001 Table 1)',
    'geometry.L2': 'Par4 passive arm length [m] (001 Table 1)',
    'geometry.r': 'Par4 base radius [m] (001 Table 1)',
    'geometry.d': 'Par4 platform length [m] (001 Table 1)',
    'geometry.h': 'Par4 parallelogram bar length [m] (001 Table 1)',
    'geometry.hi': 'Par4 offsets C_i → D_i along P_Y, per arm [m] (001 Table 1)',
    'geometry.di': 'Par4 offsets C_i → D_i along P_X, per arm [m] (001 Table 1)',
    'trajectory.radius': 'XZ circle radius [m]',
    'trajectory.frequency': 'circle frequency [Hz]',
    'trajectory.circle_phase_deg': 'circle start angle θ0 [deg]; X = cX + r sin θ, Z = cZ + r cos θ',
    'trajectory.b_amplitude_deg': 'B sine amplitude [deg]',
    'trajectory.b_frequency': 'B sine frequency [Hz]',
    'trajectory.b_phase_deg': 'B sine phase [deg]',
    'graph.recorder': 'a recorder is part of the graph (publishers wait for it)',
    'graph.peers': 'nodes the plant waits for before tick 0',
    'graph.progress_every': 'wall seconds between progress lines',
    'graph.timeout': 'wall seconds without any message before a node gives up',
    'graph.clock_every': 'the plant publishes /clock every this many ticks',
    'body.arm_mass': 'Par4 true upper-arm mass [kg]',
    'body.arm_com': 'Par4 true upper-arm centre of mass from the motor axis [m]',
    'body.arm_inertia': 'Par4 true upper-arm inertia about the motor axis [kg·m²]',
    'body.forearm_mass': 'Par4 true forearm pair mass per chain [kg]',
    'body.elbow_fraction': 'Par4 true share of the forearm mass lumped at the elbow [1]',
    'body.plate_mass': 'Par4 true travelling plate mass [kg]',
    'body.plate_inertia': 'Par4 true travelling plate inertia for θ [kg·m²]',
    'body.payload': 'Par4 true payload at the platform [kg] (001 case 2: 2)',
    'body.g': 'Par4 true gravity [m/s²]',
    'drive.gear_ratio': 'Par4 true gear ratio n (001: 25)',
    'drive.rotor_inertia': 'Par4 true motor rotor inertia [kg·m²]',
    'drive.gear_inertia': 'Par4 true gear inertia at its input [kg·m²]',
    'drive.torque_per_volt': 'Par4 true amplifier: motor torque per volt of analog input [N·m/V]',
    'drive.torque_limit': 'Par4 true amplifier saturation, motor torque [N·m]',
    'drive.counts_per_rev': 'Par4 true encoder counts per motor revolution',
    'model.body.arm_mass': 'Par4 nominal upper-arm mass [kg] (eq. 25 check)',
    'model.body.arm_com': 'Par4 nominal upper-arm centre of mass from the motor axis [m] (eq. 25 check)',
    'model.body.arm_inertia': 'Par4 nominal upper-arm inertia about the motor axis [kg·m²] (eq. 25 check)',
    'model.body.forearm_mass': 'Par4 nominal forearm pair mass per chain [kg] (eq. 25 check)',
    'model.body.elbow_fraction': 'Par4 nominal share of the forearm mass lumped at the elbow [1] (eq. 25 check)',
    'model.body.plate_mass': 'Par4 nominal travelling plate mass [kg] (eq. 25 check)',
    'model.body.plate_inertia': 'Par4 nominal travelling plate inertia for θ [kg·m²] (eq. 25 check)',
    'model.body.payload': 'Par4 nominal payload at the platform [kg] (001 case 2: 2) (eq. 25 check)',
    'model.body.g': 'Par4 nominal gravity [m/s²] (eq. 25 check)',
    'model.drive.gear_ratio': 'Par4 nominal gear ratio n (001: 25) (eq. 25 check)',
    'model.drive.rotor_inertia': 'Par4 nominal motor rotor inertia [kg·m²] (eq. 25 check)',
    'model.drive.gear_inertia': 'Par4 nominal gear inertia at its input [kg·m²] (eq. 25 check)',
    'model.drive.torque_per_volt': 'Par4 nominal amplifier: motor torque per volt of analog input [N·m/V] (eq. 25 check)',
    'model.drive.torque_limit': 'Par4 nominal amplifier saturation, motor torque [N·m] (eq. 25 check)',
    'model.drive.counts_per_rev': 'Par4 nominal encoder counts per motor revolution (eq. 25 check)',
    'body.*': 'true rigid-body parameter of the rig (mp, m1…m3 [kg], Iy [kg·m²], L1 [m], g [m/s²])',
    'model': "mass matrix of the plant's physics: exact | eq13",
    'engine': ("per-tick computation of the plant node (transition) or of the controller node (control law): "
               "numpy (reference) | numba (compiled, equal bit for bit; TAPMP only)"),
    'substeps': 'RK4 steps per servo period',
    'viscous': 'viscous friction per motor [N·s/m] (Par4: per joint at the arm [N·m·s/rad])',
    'coulomb': 'Coulomb friction per motor [N] (Par4: per joint at the arm [N·m])',
    'coulomb_velocity': 'velocity scale v_s of the smooth sign tanh(q̇ / v_s) [m/s] (Par4: [rad/s])',
    'force_limit': 'amplifier saturation per motor [N]',
    'force_per_command_unit': 'amplifier gain κ [N per command unit]',
    'encoder_lsb': 'encoder resolution [m] (0 = ideal)',
    'noise_std': 'encoder noise before quantization, standard deviation [m]',
    'command_delay': 'servo periods between a command and its application (Par4: one per joint)',
    'start': 'initial state: on_trajectory | at_rest',
    'seed': 'seed of the plant noise generator',
    'law': 'control law: apd_dc | sc_dc | pd | spd | spd_tde | sc_tde',
    'model.*': "controller's identified model parameter (mp, m1…m3 [kg], Iy [kg·m²], L1 [m], g [m/s²])",
    'model_form': "mass matrix form of the controller's model: eq13 | exact",
    'command_limit': 'controller output limit per motor [command units; Par4: V]',
    'gains.*.lambda_p': 'Λp, coupling-deviation gain [N/m] (000 eq. 25)',
    'gains.*.lambda_v': 'Λv, gain on n = ė_c + D e_c [N·s/m] (000 eq. 25)',
    'gains.*.B': 'B, coupling coefficient of ∫c [1/s] (000 eq. 22)',
    'gains.*.D': 'D, balance of synchronization and tracking [1/s] (000 eq. 24)',
    'gains.*.K_T': 'K_T, dynamics-compensation gain [1] (000 eq. 25)',
    'gains.*.K_T1': 'K_T1, dynamics-compensation gain [1] (000 eq. 38)',
    'gains.*.kp': 'proportional gain [N/m]',
    'gains.*.kv': 'velocity gain [N·s/m] (000 eq. 38)',
    'gains.*.kd': 'derivative gain [N·s/m]',
    'gains.*.beta': 'β, cross-coupling coefficient (001 eq. 13)',
    'gains.*.kp_star': 'K_P*, TDE proportional gain [1/s²] (001 eq. 23)',
    'gains.*.kd_star': 'K_D*, TDE derivative gain [1/s] (001 eq. 23)',
    'gains.*.beta_star': 'β*, TDE cross-coupling coefficient (001 eq. 23)',
    'gains.*.M_bar': 'M̄, TDE constant inertia [kg] (001 eq. 19, 25)',
    'L1': 'platform width of the inverse kinematics q_d = IK(x_d) [m] (000 eq. 2)',
    'chunk_points': 'reference points per JointTrajectory message',
    'lead_chunks': 'chunks published ahead of the plant clock',
    'output': 'path of the MCAP bag',
}


#: Ranges of scalar parameters, for the descriptors (``ros2 param describe`` shows them). The core's builders
#: check them too (and everything a range cannot say: array lengths, positivity of each element, eq. 25).
RANGES: dict[str, tuple[float, float]] = {
    'servo_period': (1e-6, 1.0), 'duration': (1e-6, 1e6), 'substeps': (1, 1000), 'command_delay': (0, 1000),
    'seed': (0, 2 ** 31 - 1), 'coulomb_velocity': (1e-12, 1e3), 'force_per_command_unit': (1e-12, 1e12),
    'encoder_lsb': (0.0, 1.0), 'noise_std': (0.0, 1.0), 'chunk_points': (1, 1_000_000), 'lead_chunks': (1, 10_000),
    'safety.watchdog_ticks': (0, 1_000_000), 'safety.command_wait': (1e-6, 3600.0), 'dac.bits': (0, 32),
    'graph.timeout': (1e-3, 1e6), 'graph.clock_every': (1, 1_000_000), 'graph.publish_every': (1, 1_000_000),
    'graph.diagnostics_every': (1, 10_000_000), 'graph.progress_every': (0.0, 1e6),
}


def describe(key: str) -> str:
    """The description of a flattened parameter name ('' if none is known)."""
    if key in DESCRIPTIONS:
        return DESCRIPTIONS[key]
    return next((d for pattern, d in DESCRIPTIONS.items() if '*' in pattern and fnmatch.fnmatchcase(key, pattern)), '')


def runtime_tunable(key: str, law: str) -> bool:
    """Only the active law's gains may change during a run."""
    return key.startswith(f'gains.{law}.')
