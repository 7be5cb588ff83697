<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The lab's Fast DDS profile (pa10_ros.dds): every node process that pa10_ros starts points Fast DDS
  at this file unless FASTRTPS_DEFAULT_PROFILES_FILE is already set.

  One change from Fast DDS's defaults: a reliable writer sends its HEARTBEAT every 50 ms instead of
  every 3 s. Readers acknowledge, and ask for what they lost, only on a heartbeat, so with the
  default a sample lost on the way (a full shared-memory or socket buffer) came back up to 3 s
  later, and waiting for the readers' acknowledgements (the sim's flush at the end of a run, a
  composed process's settle) took 1.5-3 s every time; with 50 ms it takes milliseconds
  (bench/results/dds.md). The cost: one small message per writer and reader every 50 ms.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="pa10_lab_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
