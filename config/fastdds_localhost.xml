<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile for swarm_nav trials (set through FASTRTPS_DEFAULT_PROFILES_FILE
  by the orchestrator unless the user already set one).

  A trial starts a dozen processes at once. With LOCALHOST discovery a participant that comes up
  after another one's initial announcements is only found at the next periodic announcement
  (about 3 s later), so start-up took about 4 s for 12 robots. Announcing 40 times at 100 ms
  (4 s, the span of a trial's start-up) found everyone about 1 s after the last process came up.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="swarm_nav_trial_participant" is_default_profile="true">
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
    <!--
      Reliable writers announce what they sent every 3 s by default, so a writer waiting for
      acknowledgements (the world's final flush, a lost sample's repair) waited up to 3 s.
      Every 100 ms costs a few small packets per writer and second.
    -->
    <data_writer profile_name="swarm_nav_trial_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
