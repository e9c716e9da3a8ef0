"""The default TAPMP experiment (000 Section 5.2), one law, as ``scripts/main_job.sh`` runs each of its two.

Usage: ``ros2 launch parasync_plant tapmp.launch.py law:=sc_dc [config:='tapmp_experiment.yaml /abs/mine.yaml']
[bag:=/tmp/sc_dc] [namespace:=/cab1]``
"""
from parasync_plant.launching import experiment

CONFIGS = 'tapmp_sim.yaml laws/{law}.yaml'
ARGUMENTS = {'law': ('sc_dc', 'the control law: config/laws/<law>.yaml')}


def generate_launch_description():
    return experiment(CONFIGS, ARGUMENTS)
