# What a 45° phase margin leaves of SC–DC on the TAPMP default experiment (README "Sweeps, robust tuning and the
# fair comparison"): the nominal plant with 2 ticks of command delay, the eq. 40 gains scaled — Λv (the damping,
# which sets the force ripple: ×1, ×2 and ×4.6 of the paper's), D (Λv·D is the stiffness on the coupling error),
# Λp and B — and the linearized sampled loop's margins beside each run's errors and ripple.
# parasync-sweep config/sweeps/tapmp_sc_dc_margin.yaml -o bags/sweep_sc_dc_margin
base: [../tapmp_sim.yaml, ../laws/sc_dc.yaml]
set: {plant.command_delay: 2}
design: grid
vary:
  controller.gains.sc_dc.lambda_v: {values: [1.0, 2.0, 4.6], scale: true}
  controller.gains.sc_dc.D: {values: [0.05, 0.1, 0.2, 0.3, 0.5, 1.0], scale: true}
  controller.gains.sc_dc.lambda_p: {values: [0.02, 1.0], scale: true}
  controller.gains.sc_dc.B: {values: [0.1, 1.0], scale: true}
metrics: [tracking.mae, synchronization.mae, ripple.rms, loop]
linear: true
plots:
  - {metric: loop.phase_deg.3, x: controller.gains.sc_dc.D, y: controller.gains.sc_dc.lambda_v}
  - {metric: tracking.mae.3, x: controller.gains.sc_dc.D, y: controller.gains.sc_dc.lambda_v}
