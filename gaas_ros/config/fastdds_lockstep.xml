<?xml version="1.0" encoding="UTF-8" ?>
<!-- The FastDDS participant of every gaas_ros process (ros/dds.py loads it unless the user set
     FASTRTPS_DEFAULT_PROFILES_FILE or FASTDDS_DEFAULT_PROFILES_FILE). Three settings change, each
     explained where it is set: the participant lease, the announcement period and the writers'
     heartbeat period. The lease: FastDDS drops a participant it has not heard from for this long (default 20 s); a
     stopped reader (SIGSTOP, a debugger) would be dropped, the keep-all writers would stop waiting for it
     and lockstep would lose data. With 600 s a stall up to 10 min is waited out; a longer one
     unmatches the reader and the plant ends the run with an ERROR naming it (ros/plant_peers.py).
     Transports stay the defaults (shared memory and UDP); ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
     still applies on top. -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="gaas_ros_lockstep" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>600</sec>
            </leaseDuration>
            <!-- Start-up, separate from the lease: announce this participant every 200 ms
                 instead of every 3 s. With ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST the announcements go to
                 127.0.0.1 at the ports of participant ids 0-3 only (FastDDS's initial peers range): a
                 run has five participants (the launcher's observer, four processes), so the fifth is
                 heard by the others only at their next periodic announcement, up to 3 s later by default. -->
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>200000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <!-- Start-up and stop, separate from the lease above: a reliable writer's heartbeat every
         50 ms instead of FastDDS's 3 s. A reader acknowledges only when it gets a heartbeat, so a node
         waiting at exit for its readers' acknowledgements (ros/loop_publisher.py: unacknowledged) would wait up to 3 s
         for samples the readers already have; a lost sample is repaired at this period too. -->
    <data_writer profile_name="gaas_ros_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
