# Overlay: the STM32 cabinet's wall-clock servo loop at its own 200 Hz (graph.mode: realtime).
#   scripts/run_experiment.sh config/par4_sim.yaml config/par4/case1.yaml config/laws/spd_tde.yaml config/par4_realtime.yaml
# The plant applies the newest command that answers the previous reading (zero-order hold) and counts overruns,
# late and missed commands (README "Real-time mode"). Not reproducible bit for bit, by nature.
/**:
  ros__parameters:
    graph:
      mode: realtime
      deployment: separate        # the controller a separate process, its latency part of what the servo loop sees
      clock_every: 1
      diagnostics_every: 20       # 10 Hz
