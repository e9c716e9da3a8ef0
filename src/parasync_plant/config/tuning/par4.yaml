# Robust tuning on the Par4 (001 case study 1: 40 s circle at 200 Hz), the same budget, plants and constraints for
# every law:  parasync-tune config/tuning/par4.yaml --law spd_tde -o bags/tune_spd_tde
# Plants: arm and plate masses ±5 %, the drive train's viscous and Coulomb friction ×0.5–2 (0.025–0.1 N·m·s/rad,
# 0.5–2 N·m at the arm), gear efficiency 0.90–0.96, the CAN hop on joints 3–4 only (1 or 2 ticks, below), other
# encoder-noise seeds (a Latin hypercube of 64). Ripple: the tick-to-tick change of the joint torque [N·m].
# Command delay: the master STM32 reads every encoder, computes the four commands and drives joints 1–2 itself
# (0 ticks); joints 3–4's commands cross the CAN bus to the slave board, whose free-running 200 Hz timer applies
# the last frame received at its next sample: one tick in whole ticks (the rig as modelled, README "The STM32
# cabinet profile", and the nominal plant of the graph runs). It is two when the frame misses that sample (it lands
# within its transmission time of it, drifting with the two boards' clocks, or is resent after an error frame) or
# the slave's model takes a step from its CAN receive to its DAC. 001 does not say which, so each is half of the
# plants, and joints 3–4 move together: one frame, one board.
base: [../par4_sim.yaml, ../laws/spd_tde.yaml]
set: {plant.command_delay: [0, 0, 1, 1]}
law: spd_tde
# Gains: log-uniform factors on the base gains, one per gain shared by the four joints (Table 2's ratios between
# joints kept; 2–4 dimensions for the budget, as on the TAPMP). The stiffness factors reach down to ×0.005: with
# the CAN hop's 2 ticks and the zero-order hold (≈ 2.5 ticks of phase lag, ω_c T (d + ½)) a 45° loop crosses over
# below ≈ 10 Hz, where K_D's lead leaves 45° only for a K_P of a few hundredths of Table 2's. The nominal loop
# (parasync_core.loop) meets 6 dB / 45° at 1 and 2 ticks with PD at K_P ×0.01–0.03, K_D ×0.4–0.8, and at no
# K_D in ×0.25–2 with K_P ×0.25 (tests/test_tune.py); the ranges before (×0.25–8 per joint) held no feasible
# candidate (README "The Par4 fair comparison").
gains:
  pd: {kp: [0.005, 4.0], kd: [0.1, 4.0]}
  spd: {kp: [0.005, 4.0], kd: [0.1, 4.0], beta: [0.01, 10.0]}
  spd_tde: {kp_star: [0.005, 4.0], kd_star: [0.05, 4.0], beta_star: [0.01, 10.0], M_bar: [0.05, 2.0]}
per_joint: false
plants:
  design: lhs
  samples: 64
  seed: 11
  vary:
    plant.body.arm_mass: {range: [0.95, 1.05], scale: true}
    plant.body.plate_mass: {range: [0.95, 1.05], scale: true}
    plant.viscous: {range: [0.5, 2.0], scale: true, log: true}
    plant.coulomb: {range: [0.5, 2.0], scale: true, log: true}
    plant.drive.efficiency: {range: [0.90, 0.96]}
    plant.command_delay: {values: [[0, 0, 1, 1], [0, 0, 2, 2]]}
    plant.seed: {range: [1, 1000000]}
objective:
  weights: {tracking.rmse: 1.0, synchronization.rmse: 1.0}   # 001 Tables 3–8 report RMSE
  statistic: mean
constraints:
  ripple_rms: {relative: 2.0}
  gain_margin_db: 6.0
  phase_margin_deg: 45.0
  no_trip: true
budget: {trials: 96, batch: 8, seed: 1}
