<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The lab's Fast DDS profile for a composed process (several nodes in one process, pa10_ros.run_nodes):
  that of fastdds_profiles.xml (a reliable writer's HEARTBEAT every 50 ms, the reason is there) and
  one more setting.

  fastdds.ignore_local_endpoints: the process's participant does not match its own readers with its
  own writers. The nodes of the process exchange their messages in memory (pa10_ros.intra, as
  rclcpp's intra-process communication), so a local reader must not receive the same sample again
  through DDS, and a writer's matched-reader count must count only the readers of other processes
  (the intra-process publish goes to DDS only when there is one). Endpoints of other processes
  discover and match this process's as before.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="pa10_lab_composed_participant" is_default_profile="true">
    <rtps>
      <propertiesPolicy>
        <properties>
          <property>
            <name>fastdds.ignore_local_endpoints</name>
            <value>true</value>
          </property>
        </properties>
      </propertiesPolicy>
    </rtps>
  </participant>
  <data_writer profile_name="pa10_lab_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
