<?xml version="1.0" encoding="UTF-8" ?>
<!-- The Fast DDS participant profile of every process run_scenario starts (and of its own
     monitor): only the initial announcements differ from Fast DDS's defaults (5 at 100 ms,
     then one every 3 s). The nodes start over about 1.5 s on two cores, and a participant
     created after another's initial burst has ended used to wait for its next 3 s
     announcement: 4.6-5.2 s from start to a connected graph, 1.9-2.2 s with 40 at 100 ms
     (artveh_bringup.run_env, README). Transports, localhost-only discovery
     (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) and QoS stay as rmw_fastrtps sets them. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="artveh_run" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>40</count>
            <period><nanosec>100000000</nanosec></period>
          </initialAnnouncements>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
