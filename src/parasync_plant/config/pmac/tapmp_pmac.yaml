# Overlay: 000's experiment gains (eq. 42–43) as printed, in a PMAC unit model (README "Units and conventions").
#   scripts/run_experiment.sh config/tapmp_sim.yaml config/tapmp_experiment.yaml config/pmac/tapmp_pmac.yaml config/laws/sc_dc.yaml
# The law's readings are encoder counts (100 nm grating: 1e7 counts/m, no ×32 PMAC sub-count scaling: with it
# K_T = 3e-5 would need a DAC full scale of 3.4 N, below the 15.6 N that gravity needs), its velocities counts
# per servo cycle, its output DAC counts (16 bit, ±32767 ↔ ±10 V) through a current amplifier (A/V) into the
# motor (N/A). K_T = 3e-5 compensates the model in full when u_d is read in counts (kg·counts/s²) and one DAC
# count is 1/(1e7 · 3e-5) = 3.33 mN: K_f = 10.92 N/A at 1 A/V. The two factors the paper leaves open
# (K_f·k_a and the velocity unit) are fitted to Tables 4–6 in config/pmac/fit/calibrated.yaml (config/pmac/fit/report.md).
plant:
  ros__parameters:
    drive_chain:
      volts_per_unit: 3.0518e-4   # V per DAC count: 10 V / 32767
      amps_per_volt: 1.0          # A/V, ASD240 current scaling (not in the paper; ±10 V → ±10 A assumed)
      newtons_per_amp: 10.92      # N/A, AUM5-S3 force constant: the value at which K_T = 3e-5 compensates in full
    dac:
      bits: 16                    # the PMAC's 16-bit DAC
      full_scale: 32767.0         # command units (DAC counts) at ±10 V

controller:
  ros__parameters:
    command_limit: [32767.0, 32767.0, 32767.0]   # DAC counts
    units:
      counts_per_metre: 1.0e+7    # counts/m, 100 nm grating (RGH22S30D61)
      velocity_time: 1.0e-4       # s: velocities in counts per servo cycle (10 kHz)
    gains:
      sc_dc:                      # eq. 42 as printed: Λp DAC/count, Λv DAC per count/cycle, B and D 1/s
        lambda_p: [3.8, 3.0, 4.0]
        lambda_v: [30.0, 30.0, 28.0]
        B: [0.00059, 0.00051, 0.00059]
        D: [50.0, 50.0, 50.0]
        K_T: [3.0e-5, 3.0e-5, 3.0e-5]
      apd_dc:                     # eq. 43 as printed
        kp: [3.8, 3.0, 4.0]
        kv: [30.0, 30.0, 28.0]
        K_T1: [3.0e-5, 3.0e-5, 3.0e-5]
