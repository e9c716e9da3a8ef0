"""A Par4 case study (001 Section 4.2), one law, as ``scripts/par4_job.sh`` runs each of its nine.

Usage: ``ros2 launch parasync_plant par4.launch.py case:=case3 law:=spd_tde [config:=...] [bag:=...]``
"""
from parasync_plant.launching import experiment

CONFIGS = 'par4_sim.yaml par4/{case}.yaml laws/{law}.yaml'
ARGUMENTS = {'case': ('case1', 'the case study: config/par4/<case>.yaml'),
             'law': ('spd_tde', 'the control law: config/laws/<law>.yaml')}


def generate_launch_description():
    return experiment(CONFIGS, ARGUMENTS)
