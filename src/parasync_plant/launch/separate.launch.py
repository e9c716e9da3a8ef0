"""One run in the separate deployment (one process per node: recorder, trajectory, controller, plant), as
``scripts/run_experiment.sh`` starts it for ``graph.deployment: separate`` (config/separate.yaml).

Usage: ``ros2 launch parasync_plant separate.launch.py base:=par4_sim.yaml law:=pd [config:=par4/case2.yaml]
[bag:=...]``
"""
from parasync_plant.launching import experiment

CONFIGS = '{base} laws/{law}.yaml separate.yaml'
ARGUMENTS = {'base': ('tapmp_sim.yaml', 'the platform\'s configuration: tapmp_sim.yaml or par4_sim.yaml'),
             'law': ('sc_dc', 'the control law: config/laws/<law>.yaml')}


def generate_launch_description():
    return experiment(CONFIGS, ARGUMENTS)
