# ParaSync twin fitted to the published numbers of src/parasync_plant/config/pmac/tables_4_6.yaml (000 Section 6.2, Tables 4–6 (experiment, encoders))
# base files: src/parasync_plant/config/tapmp_sim.yaml, src/parasync_plant/config/tapmp_experiment.yaml, src/parasync_plant/config/pmac/tapmp_pmac.yaml
# made by: parasync-calibrate --targets src/parasync_plant/config/pmac/tables_4_6.yaml --base src/parasync_plant/config/tapmp_sim.yaml src/parasync_plant/config/tapmp_experiment.yaml src/parasync_plant/config/pmac/tapmp_pmac.yaml --fit plant.drive_chain.newtons_per_amp --fit controller.units.velocity_time --bound controller.units.velocity_time=1e-5:1e-2 --bound plant.drive_chain.newtons_per_amp=5:50 -o src/parasync_plant/config/pmac/fit
plant:
  ros__parameters:
    drive_chain: {newtons_per_amp: 10.589801764452684}
controller:
  ros__parameters:
    units: {velocity_time: 0.0007199075969862634}
