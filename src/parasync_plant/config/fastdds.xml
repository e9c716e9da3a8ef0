<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS defaults for every ParaSync process (scripts/ros_env.sh exports FASTRTPS_DEFAULT_PROFILES_FILE).
     Only the reliable writers' heartbeat period is changed: Fast DDS's default of 3 s means a writer learns that a
     reader in another process has acknowledged its last samples up to 3 s late, and every node ends its run with
     wait_for_all_acked (its "published" counts must reach the recorder before the node exits): measured 1.7-1.8 s
     per run at the default, 0.05 s with 50 ms. The per-tick streams are read best-effort by the recorder, so the
     lock-step loop pays nothing for it. Discovery is untouched (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).
     Resource limits: Fast DDS caps every history at max_samples = 5000 whatever depth the QoS asks (rmw_fastrtps
     does not raise it), so the recorder's 10,000-deep readers held 5000 and then refused the newest samples
     (best effort: lost) instead of keeping the last 10,000; the limits below let a history be as deep as asked
     (queue_depth at most 1,000,000; memory grows only as samples arrive). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="parasync_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
    <topic>
      <resourceLimitsQos>
        <max_samples>1000000</max_samples>
        <max_samples_per_instance>1000000</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
  </data_writer>
  <data_reader profile_name="parasync_reader" is_default_profile="true">
    <topic>
      <resourceLimitsQos>
        <max_samples>1000000</max_samples>
        <max_samples_per_instance>1000000</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
  </data_reader>
</profiles>
