# SC–DC on the TAPMP default experiment against what the model does not know: motor-block and platform masses
# ±5 %, viscous friction ×0.5–2, one or two ticks of command delay, other encoder-noise seeds.
# parasync-sweep config/sweeps/tapmp_mass_friction.yaml -o bags/sweep_mass_friction
base: [../tapmp_sim.yaml, ../laws/sc_dc.yaml]
design: lhs
samples: 64
seed: 1
vary:
  plant.body.mp: {range: [0.95, 1.05], scale: true}
  plant.body.m2: {range: [0.95, 1.05], scale: true}
  plant.viscous: {range: [0.5, 2.0], scale: true, log: true}
  plant.command_delay: {values: [1, 2]}
  plant.seed: {range: [1, 100000]}
plots:
  - {metric: tracking.mae.2, x: plant.body.m2}
  - {metric: synchronization.mae.2, x: plant.viscous, y: plant.body.m2}
