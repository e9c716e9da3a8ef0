# Overlay: the paper's experiment (000 Section 6): 0.18 Hz circle + sine and the eq. 42–43 gains.
#   scripts/run_experiment.sh config/tapmp_sim.yaml config/tapmp_experiment.yaml config/laws/sc_dc.yaml
# The eq. 42 numbers are PMAC gains in units the paper does not state. They are read here in the same SI
# convention as eq. 40 (Λ in N/m and N·s/m, B and D in 1/s, K_T = K_T1 = 1): that is a much softer loop
# (Λv·D = 1.5e3 N/m against 3.0e4 in simulation), so errors are tens of µm, not the paper's Table 4 values.
# A faithful conversion needs PMAC's scaling (Ixx30 gain, DAC bits per newton, counts per metre) — README.
/**:
  ros__parameters:
    duration: 5.556               # s, one circle at 0.18 Hz
    trajectory:
      frequency: 0.18             # Hz (Section 6.2)
      b_frequency: 0.18

controller:
  ros__parameters:
    gains:
      sc_dc:                      # eq. 42
        lambda_p: [3.8, 3.0, 4.0]
        lambda_v: [30.0, 30.0, 28.0]
        B: [0.00059, 0.00051, 0.00059]
        D: [50.0, 50.0, 50.0]
        K_T: [1.0, 1.0, 1.0]
      apd_dc:                     # eq. 43
        kp: [3.8, 3.0, 4.0]
        kv: [30.0, 30.0, 28.0]
        K_T1: [1.0, 1.0, 1.0]
