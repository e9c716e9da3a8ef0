# ParaSync default experiment: the TAPMP of 000 Section 5 (simulation), 10 kHz servo, circle + sine reference.
# A ROS 2 parameter file: the same file configures the in-process runner (parasync-sim) and the nodes
# (ros2 run … --ros-args --params-file). Units are SI throughout (m, rad, N, s); see README "Units".
# Choose the law with an overlay: config/laws/apd_dc.yaml or config/laws/sc_dc.yaml.
/**:
  ros__parameters:
    use_sim_time: true
    servo_period: 1.0e-4          # s, PMAC servo cycle (000 Section 6.1: 0.0001 s)
    duration: 2.5                 # s, one full circle at 0.4 Hz
    start: on_trajectory          # flying start: plant and controller histories on the motion | at_rest
    trajectory:                   # 000 Section 5.2; start and B phase are not in the paper (README)
      center: [0.0, -0.01]        # m, (X, Z)
      radius: 0.01                # m
      frequency: 0.4              # Hz
      circle_phase_deg: 0.0       # X = cx + r sin(2π f t + φ), Z = cz + r cos(2π f t + φ): starts at home
      b_amplitude_deg: 5.0        # B = A sin(2π f_B t + φ_B)
      b_frequency: 0.4            # Hz
      b_phase_deg: 0.0
    graph:                        # node graph only (ignored by the in-process runner)
      recorder: true              # a recorder is part of the graph: publishers wait for it too
      timeout: 30.0               # s of wall time without progress before a node gives up
      deployment: composed        # plant + controller in one process, one loop (cabinet_node) | separate
      cpu_affinity: split         # the lock-step pair on one core, trajectory + recorder on the others | none
      wait: waitset               # block in one rcl wait set, take straight from it (no core burnt) | executor
      clock_every: 100            # /clock every 100 ticks (10 ms): the nodes' ROS time; lock-step never reads it

plant:
  ros__parameters:
    # The rig's "true" body and drive train. The controller's model keeps the paper's identified values
    # (000 Section 3); the differences are what an identification leaves: +0.4 % platform, +0.3 %/+4.3 %/+0.2 %
    # motor-block masses, +0.4 % Iy. Together with the friction below they are chosen (by simulation, see
    # README "Default non-idealities") so that APD–DC's tracking errors have the magnitude and the pattern
    # of 000 Table 1 (a few µm, middle motor q2 the worst): with Λp = 8000 N/m, 1 µm is only 8 mN of
    # unmodelled force.
    body: {mp: 1.842, m1: 4.79, m2: 2.03, m3: 4.785, Iy: 7.8e-3, L1: 0.09, g: 9.8}
    model: exact                  # diag(mp, mp, Iy) + Jᵀ diag(m1, m2, m3) J (eq 13 as printed assumes m1 = m3)
    substeps: 1                   # RK4 steps per servo period
    viscous: [0.3, 1.2, 0.35]     # N·s/m per motor (unmodelled by the controller)
    coulomb: [0.02, 0.10, 0.025]  # N per motor, smooth sign tanh(q̇ / coulomb_velocity)
    coulomb_velocity: 1.0e-4      # m/s
    force_limit: [300.0, 300.0, 300.0]   # N, amplifier saturation
    force_per_command_unit: 1.0   # N per command unit (SI convention: command = force)
    encoder_lsb: 1.0e-7           # m, 100 nm grating (RGH22S30D61)
    noise_std: 2.0e-8             # m, encoder read noise before quantization
    command_delay: [1, 1, 1]      # servo periods of computation delay per motor (command k applied from t_(k+1))
    seed: 1
    engine: numba                 # the plant's kernels compiled (numpy: run by CPython; the same numbers, tested)
    safety:                       # the cabinet's supervision (README "Cabinet safety"); none trips in a healthy run
      following_warning: [5.0e-5, 5.0e-5, 5.0e-5]   # m, warning level of |q_d − q| (PMAC Ixx12)
      following_fatal: [5.0e-4, 5.0e-4, 5.0e-4]     # m, fatal level: amplifiers off (PMAC Ixx11)
      soft_min: [-0.04, -0.04, -0.04]               # m, soft position limits per motor
      soft_max: [0.04, 0.04, 0.04]
      watchdog_ticks: 10          # no valid command for 10 periods (1 ms) → amplifiers off
      command_wait: 60.0          # s of wall time the lock-step plant waits before a command counts missing
      disabled: brake             # coast | brake (dynamic braking when the amplifiers are off)
      brake_damping: [200.0, 200.0, 200.0]          # N·s/m
    dac:
      bits: 0                     # 0: no DAC quantization in the paper's simulation (16 for a ±10 V PMAC DAC)
      full_scale: 300.0           # command units at full DAC output (= the amplifier limit here)

controller:
  ros__parameters:
    law: sc_dc                    # apd_dc | sc_dc | pd | spd | spd_tde | sc_tde (parasync_core.control.laws)
    engine: numba                 # the law's kernels compiled (numpy: run by CPython; the same numbers, tested)
    model: {mp: 1.835, m1: 4.776, m2: 1.946, m3: 4.775, Iy: 7.768e-3, L1: 0.09, g: 9.8}  # identified (000 Sec. 3)
    model_form: eq13              # the controller computes M(x), C(x, ẋ) with eq 13 as printed
    command_limit: [300.0, 300.0, 300.0]
    gains:
      sc_dc:                      # eq 40, SI reading: Λp in N/m, Λv in N·s/m, B and D in 1/s, K_T = 1
        lambda_p: [8000.0, 8000.0, 8850.0]
        lambda_v: [150.0, 158.5, 108.5]
        B: [0.0005, 8.1, 1.5]
        D: [200.0, 200.0, 200.0]
        K_T: [1.0, 1.0, 1.0]
      apd_dc:                     # eq 41: k_p = Λp, k_v = Λv, K_T1 = K_T
        kp: [8000.0, 8000.0, 8850.0]
        kv: [150.0, 158.5, 108.5]
        K_T1: [1.0, 1.0, 1.0]
      # 001's laws on the TAPMP (README "Every controller on both platforms"): the APD–DC stiffness and damping,
      # SPD–TDE with K_P = M̄ K_P*, K_D = M̄ K_D* (001 Remark 3) and M̄ = 3 kg (eq. 25: ‖I − M⁻¹M̄‖ = 0.65 at home)
      pd: {kp: [8000.0, 8000.0, 8850.0], kd: [150.0, 158.5, 108.5]}
      spd: {kp: [8000.0, 8000.0, 8850.0], kd: [150.0, 158.5, 108.5], beta: [0.2, 0.2, 0.2]}
      spd_tde: {kp_star: [2666.7, 2666.7, 2950.0], kd_star: [50.0, 52.83, 36.17], beta_star: [0.2, 0.2, 0.2],
                M_bar: [3.0, 3.0, 3.0]}
      sc_tde:                     # SC–DC's coupling with time-delay estimation instead of the model (000's future work)
        lambda_p: [8000.0, 8000.0, 8850.0]
        lambda_v: [150.0, 158.5, 108.5]
        B: [0.0005, 8.1, 1.5]
        D: [200.0, 200.0, 200.0]
        M_bar: [3.0, 3.0, 3.0]

trajectory:
  ros__parameters:
    L1: 0.09                      # m, the cabinet's nominal platform width for q_d = IK(x_d) (eq. 2)
    chunk_points: 500             # reference points per JointTrajectory message (0.05 s)
    lead_chunks: 4                # chunks kept ahead of /clock (the controller's rotary buffer)

recorder:
  ros__parameters:
    output: bags/run.mcap
