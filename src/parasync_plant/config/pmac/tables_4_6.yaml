# Targets of parasync-calibrate --targets: 000's experiment tables (Section 6.2, Tables 4–6), printed in µm and µrad,
# computed from the encoders. The printed cells have one source, parasync_core/platforms/tapmp/paper.py (the TAPMP
# report prints them beside an experiment run's values); every cell cites its table and row there, and the fit
# minimizes ln(simulated / printed) over all of them.
published: tapmp.tables_4_6
plausible:
  plant.drive_chain.newtons_per_amp:
    range: [5.0, 500.0]
    why: 'at the assumed 1 A/V this is k_a·K_f in N/V: amplifiers 0.5–5 A/V (±10 V → ±5…±50 A), ironless linear motors 10–100 N/A'
  controller.units.velocity_time:
    range: [1.0e-4, 1.0e-3]
    why: "PMAC's velocity units: counts per servo cycle (its servo filter, 1e-4 s) … counts per millisecond (its motion programs)"
