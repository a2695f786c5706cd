<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profiles for tests and the bring-up, given to Fast DDS through
  FASTRTPS_DEFAULT_PROFILES_FILE (pulltoy_ros.testing.ros_environment() sets it):
  - participants: many quick initial announcements, so that processes started together
    discover each other in tens of milliseconds instead of the default bimodal 80 ms / 2.4-3 s;
  - writers: a heartbeat every 100 ms instead of 3 s. A reliable reader notices a lost sample
    from the next one's sequence number, but the last sample of a run only from a heartbeat:
    with 3 s, a recorder stopped at the end of a run (its drain waits 0.3 s for stragglers)
    missed a last state lost once on the way (a clean-clone run: 219 ball/odom against 220
    robot/odom, and a namespaced bag without its last /clock tick).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="pulltoy_fast_discovery" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>10</count>
              <period>
                <sec>0</sec>
                <nanosec>20000000</nanosec>
              </period>
            </initialAnnouncements>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="pulltoy_fast_repair" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
