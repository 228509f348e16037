<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS discovery timing for Avalon (scripts/env.sh exports FASTRTPS_DEFAULT_PROFILES_FILE
  to this file unless it is already set; on the boat, export it yourself or merge it into
  yours).

  Why: a node restarted after kill -9 was sometimes seen by the others only at the next
  periodic participant announcement, 3 s by default (measured: "back after 3.00 s" in
  tests/avalon_tools/test_launcher.py at load 0.6), so a restarted IMU node could leave the
  boat without heading for 3 s. Announcing every 1 s bounds that; the initial burst is
  denser too. The cost is one small packet per participant per second.
  ROS_AUTOMATIC_DISCOVERY_RANGE / ROS_DOMAIN_ID still apply on top of this profile.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="avalon_discovery" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>10</count>
            <period><nanosec>50000000</nanosec></period>
          </initialAnnouncements>
          <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          <leaseDuration><sec>10</sec></leaseDuration>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
