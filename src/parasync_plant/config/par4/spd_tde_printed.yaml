# SPD–TDE with Table 2's gains as printed (001): M̄ = 0.0006 V·s²/rad. With the plausible drive train its sampled
# loop is unstable (README "Hazard: SPD–TDE as printed"): add after a case and the law, e.g.
#   .venv/bin/parasync-sim config/par4_sim.yaml config/par4/case2.yaml config/laws/spd_tde.yaml \
#       config/par4/spd_tde_printed.yaml
controller:
  ros__parameters:
    gains:
      spd_tde:
        kp_star: [4200.0, 4200.0, 4150.0, 4100.0]
        kd_star: [400.0, 400.0, 395.0, 390.0]
        M_bar: [0.0006, 0.0006, 0.0006, 0.0006]
