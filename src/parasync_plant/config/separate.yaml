# Overlay: one process per node (recorder, trajectory, controller, plant) instead of the composed cabinet.
#   scripts/run_experiment.sh config/tapmp_sim.yaml config/laws/sc_dc.yaml config/separate.yaml
# Each tick is then two cross-process round trips (README "Speed"); the numbers are the same bit for bit.
/**:
  ros__parameters:
    graph:
      deployment: separate
