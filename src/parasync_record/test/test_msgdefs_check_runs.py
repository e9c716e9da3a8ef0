"""The bag's ros2msg schemas carry every nested definition; the job scripts' pre-check refuses a bad run."""
from parasync_record import check_runs
from parasync_record.msgdefs import DELIMITER, full_definition, split_type


def test_joint_state_schema_nests_header_and_time_once():
    text = full_definition('sensor_msgs/msg/JointState')
    assert text.startswith('# This is a message that holds data')
    assert text.count(DELIMITER) == 2
    assert text.index('MSG: std_msgs/Header') < text.index('MSG: builtin_interfaces/Time')
    assert split_type('sensor_msgs/JointState') == split_type('sensor_msgs/msg/JointState')


def test_check_runs_names_the_refused_run(tmp_path, capsys):
    assert check_runs.main([f'missing|{tmp_path / "nowhere.yaml"}']) == 2
    err = capsys.readouterr().err
    assert err.startswith('[check] run missing: configuration error:') and 'nowhere.yaml' in err
