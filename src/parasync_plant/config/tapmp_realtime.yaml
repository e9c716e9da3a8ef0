# Overlay: the cabinet's wall-clock servo loop (graph.mode: realtime) at a rate this machine holds.
#   scripts/run_experiment.sh config/tapmp_sim.yaml config/tapmp_realtime.yaml config/laws/sc_dc.yaml
# The plant integrates one RK4 step per 1 ms servo period, applies the newest command that has arrived
# (zero-order hold) and counts overruns, late and missed commands (README "Real-time mode"). Not
# reproducible bit for bit, by nature; lock-step (the default) is.
/**:
  ros__parameters:
    servo_period: 1.0e-3          # s: 1 kHz (PMAC's 10 kHz is out of reach for Python processes over DDS)
    graph:
      mode: realtime
      deployment: separate        # the controller a separate process, its latency part of what the servo loop sees
      clock_every: 10             # /clock at 100 Hz: every /clock wakes every use_sim_time node
      diagnostics_every: 100      # 10 Hz

controller:
  ros__parameters:
    engine: numba                 # compiled control law (equal bit for bit); numpy needs ≈ 0.3 ms per tick

plant:
  ros__parameters:
    engine: numba                 # compiled per-tick transition (equal bit for bit); numpy needs ≈ 0.4 ms per tick
    substeps: 1                   # RK4 steps per servo period
    command_delay: [0, 0, 0]      # the transport is the delay: a command answers the previous reading
    safety:
      watchdog_ticks: 20          # 20 ms without a fresh command → amplifiers off
