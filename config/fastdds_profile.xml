<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile of every hand-grip process (the node, the CLI, the Python Client,
  the demo), applied by hand_grip_node.ros.discovery only where the user has set no profile of
  their own (FASTRTPS_DEFAULT_PROFILES_FILE / FASTDDS_DEFAULT_PROFILES_FILE unset, no
  DEFAULT_FASTRTPS_PROFILES.xml in the working directory) and the middleware is rmw_fastrtps.
  It changes one value; the domain (ROS_DOMAIN_ID) and the discovery range
  (ROS_AUTOMATIC_DISCOVERY_RANGE, e.g. LOCALHOST) stay the middleware's: rmw_fastrtps loads this
  profile first and applies them on top of it (rmw_fastrtps_shared_cpp participant.cpp).

  Why (measured: hand_grip_node/NODE.md "Discovery"): a participant that discovers a new one
  answers it with its own DATA(p) at once; a new process receives that answer about 1 ms after
  its first announcement and, in most runs, drops it, and then learns of the node only from the
  node's next periodic announcement: Fast DDS' default period is 3 s (leaseAnnouncement, Fast
  DDS 2.14 "DiscoverySettings"), so `hand-grip evaluate` waited 0-3 s for discovery.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="hand_grip" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <!-- period of the participant's announcements, s: bounds how long a new process
               waits for discovery when the first answer is dropped. Estimate: 0.25 s keeps
               evaluate within 1.5 s of its simulation (its other start-up is ~1 s); Fast DDS'
               default is 3 s, far below the default lease duration of 20 s, as this is. -->
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>250000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
