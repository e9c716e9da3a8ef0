# Targets of parasync-calibrate --targets: 000's experiment tables (Section 6.2), printed in µm and µrad, computed
# from the encoders. Every cell cites its table and row; the fit minimizes ln(simulated / printed) over all of them.
source: '000 Section 6.2, Tables 4–6 (experiment, encoders)'
basis: encoders
scale: 1.0e-6
targets:
  - {law: apd_dc, group: tracking, stat: std, values: [4.93, 5.98, 4.27], cite: 'Table 4, APD–DC, STD'}
  - {law: apd_dc, group: tracking, stat: mae, values: [4.16, 5.00, 3.62], cite: 'Table 4, APD–DC, MAE'}
  - {law: sc_dc, group: tracking, stat: std, values: [1.59, 2.02, 1.54], cite: 'Table 4, Proposed, STD'}
  - {law: sc_dc, group: tracking, stat: mae, values: [1.17, 1.43, 1.21], cite: 'Table 4, Proposed, MAE'}
  - {law: apd_dc, group: synchronization, stat: std, values: [2.17, 1.86, 2.16], cite: 'Table 5, APD–DC, STD'}
  - {law: apd_dc, group: synchronization, stat: mae, values: [1.89, 1.47, 1.89], cite: 'Table 5, APD–DC, MAE'}
  - {law: sc_dc, group: synchronization, stat: std, values: [0.65, 0.88, 0.46], cite: 'Table 5, Proposed, STD'}
  - {law: sc_dc, group: synchronization, stat: mae, values: [0.51, 0.62, 0.37], cite: 'Table 5, Proposed, MAE'}
  - {law: apd_dc, group: task, stat: std, values: [5.98, 1.87, 33.01], cite: 'Table 6, APD–DC, STD (X µm, Z µm, B µrad)'}
  - {law: apd_dc, group: task, stat: mae, values: [5.00, 1.63, 26.55], cite: 'Table 6, APD–DC, MAE (X µm, Z µm, B µrad)'}
  - {law: sc_dc, group: task, stat: std, values: [2.02, 0.39, 14.21], cite: 'Table 6, Proposed, STD (X µm, Z µm, B µrad)'}
  - {law: sc_dc, group: task, stat: mae, values: [1.43, 0.32, 10.17], cite: 'Table 6, Proposed, MAE (X µm, Z µm, B µrad)'}
plausible:
  plant.drive_chain.newtons_per_amp:
    range: [5.0, 500.0]
    why: 'at the assumed 1 A/V this is k_a·K_f in N/V: amplifiers 0.5–5 A/V (±10 V → ±5…±50 A), ironless linear motors 10–100 N/A'
  controller.units.velocity_time:
    range: [1.0e-4, 1.0e-3]
    why: "PMAC's velocity units: counts per servo cycle (its servo filter, 1e-4 s) … counts per millisecond (its motion programs)"
