# Overlay: rehearse faults on the TAPMP (README "The cabinet"). Times are sim time [s]; motors from 1.
#   scripts/run_experiment.sh config/tapmp_sim.yaml config/laws/sc_dc.yaml config/tapmp_faults.yaml
# glitch has no start: it waits for its service,  ros2 service call /plant/fault/glitch std_srvs/srv/Trigger
plant:
  ros__parameters:
    faults:
      names: [loss_q1, push_q2, noisy_q3, glitch]
      loss_q1: {kind: efficiency, start: 0.5, motors: [1], value: 0.85}            # actuator at 85 % from 0.5 s
      push_q2: {kind: load_step, start: 1.0, duration: 0.2, motors: [2], value: 2.0}  # +2 N on q2 for 0.2 s
      noisy_q3: {kind: noise_burst, start: 1.5, duration: 0.1, motors: [3], value: 5.0e-7}  # 0.5 µm noise
      glitch: {kind: encoder_stuck, duration: 0.005, motors: [3]}                   # on request
