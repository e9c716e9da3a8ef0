# ParaSync: the Par4-like 4-DOF parallel robot of 001 (Tran et al., Machines 2023) on its STM32 cabinet, 200 Hz.
# A ROS 2 parameter file, like tapmp_sim.yaml: the same file configures the in-process runner (parasync-sim) and
# the nodes. SI units inside (m, rad, N·m, s); the command is the amplifier's analog input in volts.
# Add a case (config/par4/case{1,2,3}.yaml) and a law (config/laws/{pd,spd,spd_tde}.yaml), e.g.
#   scripts/run_experiment.sh config/par4_sim.yaml config/par4/case3.yaml config/laws/spd_tde.yaml
# Every assumed number is explained in README "The 4-DOF robot".
/**:
  ros__parameters:
    use_sim_time: true
    platform: par4
    scenario: case1               # label reported in run_info; the report groups runs by it
    servo_period: 0.005           # s (001 Section 4.2: sampling time 0.005 s)
    duration: 40.0                # s (001 Section 4.2: execution time 40 s)
    start: on_trajectory          # flying start: plant and controller histories on the motion | at_rest
    geometry:                     # Table 1 [m]
      L1: 0.181                   # active arm
      L2: 0.498                   # passive arm (forearm)
      r: 0.1365                   # base radius
      d: 0.080                    # platform length
      h: 0.080                    # parallelogram bars
      hi: [0.0207, 0.0207, 0.0207, 0.0207]
      di: [0.0207, 0.0207, 0.0207, 0.0207]
    trajectory:                   # expression 38 is missing: a horizontal circle, README
      center: [0.0, -0.04, -0.5]  # m (X, Y, Z); Y = −h/2 centres the four ball pairs on the base axis
      radius: 0.1                 # m (100 mm)
      angular_frequency: 0.6283185307179586   # rad/s (0.2π)
      phase_deg: 0.0              # X = cX + r cos(ωt + φ), Y = cY + r sin(ωt + φ)
      theta_deg: 0.0              # platform angle θ, constant
    graph:
      recorder: true
      timeout: 30.0

plant:
  ros__parameters:
    # body.* and drive.*: the robot's own numbers (assumed, 001 gives none), one source for the plant and the
    # controller's model: parasync_core/platforms/par4/dynamics.py BODY, DRIVE_TRAIN (README "The 4-DOF robot":
    # 0.7 kg upper arms, 0.2 kg forearm pairs, a 0.8 kg two-bar plate; MR-JE-40A in torque mode, HG-KN43, 1:25
    # planetary gear with η = 0.94).
    # viscous, coulomb: the drive train's friction at the arm (dynamics.py MOTOR_FRICTION through the gear:
    # 0.05 N·m·s/rad, 1 N·m), the platform's defaults; set them here only to change the rig
    coulomb_velocity: 0.05        # rad/s, smooth sign tanh(q̇ / v_s)
    command_delay: [0, 0, 0, 0]   # ticks; [0, 0, 1, 1] adds the CAN hop to the slave board's joints 3–4
    substeps: 2                   # RK4 steps per servo period
    seed: 1
    engine: numba                 # the plant's kernels compiled (numpy: run by CPython; the same numbers, tested)
    safety:                       # the cabinet (README "Cabinet safety"), in rad at the arm
      following_warning: [0.0087, 0.0087, 0.0087, 0.0087]   # 0.5°
      following_fatal: [0.0873, 0.0873, 0.0873, 0.0873]     # 5°: amplifiers off (an unstable run trips)
      soft_min: [-0.5, -0.5, -0.5, -0.5]                    # rad
      soft_max: [1.4, 1.4, 1.4, 1.4]
      watchdog_ticks: 2           # no valid command for 10 ms → amplifiers off
      disabled: brake
      brake_damping: [20.0, 20.0, 20.0, 20.0]               # N·m·s/rad at the arm (dynamic braking)

controller:
  ros__parameters:
    law: spd_tde                  # pd | spd | spd_tde (001); apd_dc | sc_dc | sc_tde (config/laws/*.yaml)
    engine: numba                 # the law's kernels compiled (numpy: run by CPython; the same numbers, tested)
    command_limit: [8.0, 8.0, 8.0, 8.0]   # V: the amplifier's analog torque input range (TDE sees the clipped value)
    # model.body.*, model.drive.*: the controller's nominal robot (CAD values, no payload; the eq. 25 check) —
    # the robot's own numbers (dynamics.py BODY, DRIVE_TRAIN) unless set here
    gains:                        # Table 2, read in V per rad of arm angle (README "Units")
      pd:
        kp: [55.0, 55.0, 53.5, 40.0]          # K_P1 [V/rad]
        kd: [0.5, 0.5, 0.45, 0.25]            # K_D1 [V·s/rad]
      spd:                        # Table 2's SPD row is empty: K_P2 = K_P1, K_D2 = K_D1, β₂ by Remark 3 (README)
        kp: [55.0, 55.0, 53.5, 40.0]
        kd: [0.5, 0.5, 0.45, 0.25]
        beta: [0.4, 0.4, 0.4, 0.4]
      spd_tde:                    # Table 2 with M̄ × 8 and K_P*, K_D* ÷ 8: the same M̄ K_P*, M̄ K_D*, more damping
        kp_star: [525.0, 525.0, 518.75, 512.5]      # K_P* [1/s²] (Table 2: 4200, 4200, 4150, 4100)
        kd_star: [50.0, 50.0, 49.375, 48.75]        # K_D* [1/s] (Table 2: 400, 400, 395, 390)
        beta_star: [0.15, 0.15, 0.15, 0.15]         # β*
        M_bar: [0.0048, 0.0048, 0.0048, 0.0048]     # M̄ [V·s²/rad] (Table 2: 0.0006, unstable: README "Hazard");
                                                    # L = Ts = 0.005 s; as printed: config/par4/spd_tde_printed.yaml
      # 000's laws on the Par4 (README "Every controller on both platforms"), dynamics compensation from model.*:
      apd_dc: {kp: [55.0, 55.0, 53.5, 40.0], kv: [0.5, 0.5, 0.45, 0.25], K_T1: [1.0, 1.0, 1.0, 1.0]}   # PD + model
      sc_dc:                      # Λv D = K_P1 (PD's stiffness), Λv = K_D1; Λp, B by trial. UNSTABLE in the linear
        # sense (parasync-sim --check: ρ = 1.013, a 12 Hz mode on joint 4): the coupling adds stiffness and ∫ action
        # to PD's loop, no damping; only the Coulomb term holds it (without it the run trips; README "Every controller")
        lambda_p: [20.0, 20.0, 20.0, 20.0]
        lambda_v: [0.5, 0.5, 0.45, 0.25]
        B: [5.0, 5.0, 5.0, 5.0]
        D: [110.0, 110.0, 118.9, 160.0]
        K_T: [1.0, 1.0, 1.0, 1.0]
      sc_tde:                     # SPD–TDE's scale: Λv = M̄ K_D*, Λv D = M̄ K_P*; Λp, B by trial (0.5, 1: case 2 diverges)
        lambda_p: [0.1, 0.1, 0.1, 0.1]
        lambda_v: [0.24, 0.24, 0.24, 0.24]
        B: [0.1, 0.1, 0.1, 0.1]
        D: [10.5, 10.5, 10.5, 10.5]
        M_bar: [0.0048, 0.0048, 0.0048, 0.0048]     # SPD–TDE's M̄ (0.0006: case 2 diverges, README "Hazard")

trajectory:
  ros__parameters:
    chunk_points: 200             # reference points per message (1 s)
    lead_chunks: 4

recorder:
  ros__parameters:
    output: bags/run.mcap
