# The test-only dual-drive gantry (tests/platforms/parasync_stage2): 1 kHz, a 5 cm sine on the beam, a small yaw.
/**:
  ros__parameters:
    use_sim_time: true
    platform: stage2
    servo_period: 1.0e-3
    duration: 2.0
    trajectory: {amplitude: 0.05, frequency: 0.5, yaw_amplitude_deg: 0.05, yaw_frequency: 1.0}
    graph: {recorder: true, timeout: 60.0, clock_every: 10}

plant:
  ros__parameters:
    body: {m: 8.2, I: 0.62, w: 0.8, mc: 1.52}
    viscous: [2.0, 2.5]
    coulomb: [1.0, 1.2]
    coulomb_velocity: 1.0e-3
    force_limit: [400.0, 400.0]
    encoder_lsb: 1.0e-7
    noise_std: 2.0e-8
    command_delay: 1
    seed: 3
    engine: numba
    safety: {following_fatal: [0.002, 0.002], soft_min: [-0.2, -0.2], soft_max: [0.2, 0.2]}

controller:
  ros__parameters:
    law: sc_dc
    engine: numba
    model: {m: 8.0, I: 0.6, w: 0.8, mc: 1.5}
    command_limit: [400.0, 400.0]
    gains:
      pd: {kp: [40000.0, 40000.0], kd: [600.0, 600.0]}
      spd: {kp: [40000.0, 40000.0], kd: [600.0, 600.0], beta: [0.2, 0.2]}
      spd_tde: {kp_star: [10000.0, 10000.0], kd_star: [150.0, 150.0], beta_star: [0.2, 0.2], M_bar: [4.0, 4.0]}
      apd_dc: {kp: [40000.0, 40000.0], kv: [600.0, 600.0], K_T1: [1.0, 1.0]}
      sc_dc: {lambda_p: [40000.0, 40000.0], lambda_v: [600.0, 600.0], B: [1.0, 1.0], D: [60.0, 60.0], K_T: [1.0, 1.0]}
      sc_tde: {lambda_p: [40000.0, 40000.0], lambda_v: [600.0, 600.0], B: [1.0, 1.0], D: [60.0, 60.0],
               M_bar: [4.0, 4.0]}

trajectory:
  ros__parameters:
    w: 0.8

recorder:
  ros__parameters:
    output: bags/stage2.mcap
