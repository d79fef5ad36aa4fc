<?xml version="1.0" encoding="UTF-8" ?>
<!-- palm's QoS, one file for both vendors.
     Fast DDS loads it natively (participant profiles and data_writer/data_reader profiles).
     palm's Cyclone backend reads the data_writer/data_reader profiles of this same file and applies
     them through the Cyclone C API; Cyclone's network settings live in cyclone-<network>.xml beside it.
     Participant profiles are named palm.participant.<network>: loopback (tests, one host, 127.0.0.1 only),
     shm (one host: loopback's discovery, data by Fast DDS's shared-memory transport between Fast DDS
     participants, UDP on 127.0.0.1 to the others),
     default (multicast discovery on every interface), udp (UDPv4 only, no shared memory: network
     namespaces that emulate hosts on one kernel), unicast (UDPv4 only, discovery by unicast to the
     node's peer list, no multicast needed: the addresses of --peers become the initial peers).
     Every profile keeps data-sharing off, so no shared-memory segment is left behind by a killed node.
     Every profile allows 64 instances (Fast DDS's default is 10: more than 10 fingers would lose
     samples of the 11th) and at least 16 samples per instance: a per-instance limit equal to the
     KEEP_LAST depth makes a Fast DDS reliable writer block while samples are unacknowledged
     (seen as stalls of lockstep resends). Both vendors apply the resource limits. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>palm_udp_loopback</transport_id>
        <type>UDPv4</type>
        <!-- Fast DDS 2.9 matches the whitelist against addresses only ("lo" does not match) -->
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
        <!-- initial peers with port 0 expand to participant ids 0..N-1 (default 4) -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>palm_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
      <!-- unicast: each peer address expands to the discovery ports of participant ids 0..15 (a
           host's participants; Cyclone's cyclone-unicast.xml allows the same indices) -->
      <transport_descriptor>
        <transport_id>palm_udp_unicast</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>16</maxInitialPeersRange>
      </transport_descriptor>
      <!-- shm: Fast DDS's shared-memory transport between participants of one host (segments under
           /dev/shm, removed by a participant that ends cleanly; palm removes a killed one's) -->
      <transport_descriptor>
        <transport_id>palm_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="palm.participant.loopback">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports><transport_id>palm_udp_loopback</transport_id></userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>1</sec><nanosec>0</nanosec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>100000000</nanosec></leaseAnnouncement>
            <initialAnnouncements><count>5</count><period><sec>0</sec><nanosec>50000000</nanosec></period></initialAnnouncements>
          </discovery_config>
          <!-- a non-empty metatraffic unicast list suppresses the default multicast locator -->
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
    <participant profile_name="palm.participant.shm">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports><transport_id>palm_shm</transport_id><transport_id>palm_udp_loopback</transport_id></userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>1</sec><nanosec>0</nanosec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>100000000</nanosec></leaseAnnouncement>
            <initialAnnouncements><count>5</count><period><sec>0</sec><nanosec>50000000</nanosec></period></initialAnnouncements>
          </discovery_config>
          <!-- a non-empty metatraffic unicast list suppresses the default multicast locator -->
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <!-- no defaultUnicastLocatorList: each transport gives its own (the SHM transport its
             port, UDP 127.0.0.1 by the whitelist); an explicit UDP list would leave SHM unused -->
      </rtps>
    </participant>
    <participant profile_name="palm.participant.default">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>1</sec><nanosec>0</nanosec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>100000000</nanosec></leaseAnnouncement>
            <initialAnnouncements><count>5</count><period><sec>0</sec><nanosec>50000000</nanosec></period></initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <participant profile_name="palm.participant.udp">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports><transport_id>palm_udp</transport_id></userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>1</sec><nanosec>0</nanosec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>100000000</nanosec></leaseAnnouncement>
            <initialAnnouncements><count>5</count><period><sec>0</sec><nanosec>50000000</nanosec></period></initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <participant profile_name="palm.participant.unicast">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports><transport_id>palm_udp_unicast</transport_id></userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>1</sec><nanosec>0</nanosec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>100000000</nanosec></leaseAnnouncement>
            <initialAnnouncements><count>5</count><period><sec>0</sec><nanosec>50000000</nanosec></period></initialAnnouncements>
          </discovery_config>
          <!-- the peers of --peers replace this list (palm's transport); alone, this host only -->
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
    <!-- per-cycle streams, every sample delivered (lockstep); deadline = 4 periods of 5 ms unless the node ties it to its period -->
    <data_writer profile_name="palm.cycle.reliable">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <!-- Fast DDS only: heartbeats every 5 ms so a lost sample is repaired well within the deadline
           (the default is 3 s; Cyclone repairs on its own schedule) -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>20000000</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration><announcement_period><sec>0</sec><nanosec>100000000</nanosec></announcement_period></liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <!-- per-cycle streams, newest sample wins (realtime) -->
    <data_writer profile_name="palm.cycle.best_effort">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>20000000</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration><announcement_period><sec>0</sec><nanosec>100000000</nanosec></announcement_period></liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <!-- Hot standby: the liveliness of a writer of the wrench, finger-command and grasp-feasibility streams is MANUAL_BY_TOPIC
         with a lease of 50 ms (the realtime per-cycle DEADLINE): only writing asserts it, so a replica whose
         loop stops writing (killed, frozen, stuck) loses ownership at the readers of both vendors within the
         lease. Measured: a Cyclone 0.10 reader passes ownership on at the owner's liveliness lease only,
         never at a missed deadline (with the AUTOMATIC 500 ms lease of the other profiles: 500 ms after a
         SIGKILL, never while a live owner stops writing); a Fast DDS 2.9 reader passes it on at its deadline.
         A replica writes every period, so the lease costs no traffic of its own (AUTOMATIC liveliness would
         need announcements more often than the lease). -->
    <!-- hot standby (the wrench, finger-command and grasp-feasibility streams): as palm.cycle.reliable, EXCLUSIVE ownership; strength 1 for a node started without a replica number, which each replica overrides with its own (palm_planner, palm_coordinator: replica N, strength N) -->
    <data_writer profile_name="palm.cycle.reliable.exclusive">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <!-- Fast DDS only: heartbeats every 5 ms so a lost sample is repaired well within the deadline
           (the default is 3 s; Cyclone repairs on its own schedule) -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>20000000</nanosec></period></deadline>
        <liveliness><kind>MANUAL_BY_TOPIC</kind><lease_duration><sec>0</sec><nanosec>50000000</nanosec></lease_duration><announcement_period><sec>0</sec><nanosec>20000000</nanosec></announcement_period></liveliness>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <ownershipStrength><value>1</value></ownershipStrength>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <!-- hot standby (the wrench, finger-command and grasp-feasibility streams): as palm.cycle.best_effort, EXCLUSIVE ownership; strength 1 for a node started without a replica number, which each replica overrides with its own (palm_planner, palm_coordinator: replica N, strength N) -->
    <data_writer profile_name="palm.cycle.best_effort.exclusive">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>20000000</nanosec></period></deadline>
        <liveliness><kind>MANUAL_BY_TOPIC</kind><lease_duration><sec>0</sec><nanosec>50000000</nanosec></lease_duration><announcement_period><sec>0</sec><nanosec>20000000</nanosec></announcement_period></liveliness>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <ownershipStrength><value>1</value></ownershipStrength>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <!-- per-finger static facts: late joiners get every finger at once -->
    <data_writer profile_name="palm.descriptor">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <!-- Fast DDS only: Cyclone's first (pre-emptive) ACKNACK carries count 0, which Fast DDS 2.9
           ignores, so a Cyclone reader that joins late gets the kept samples only at the writer's
           next heartbeat: 3.3 s with the default period of 3 s, 0.1-0.3 s with this one -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration><announcement_period><sec>0</sec><nanosec>100000000</nanosec></announcement_period></liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <!-- node health: a monitor that starts late sees the last report of each node -->
    <data_writer profile_name="palm.diagnostics">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <!-- Fast DDS only: Cyclone's first (pre-emptive) ACKNACK carries count 0, which Fast DDS 2.9
           ignores, so a Cyclone reader that joins late gets the kept samples only at the writer's
           next heartbeat: 3.3 s with the default period of 3 s, 0.1-0.3 s with this one -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration><announcement_period><sec>0</sec><nanosec>100000000</nanosec></announcement_period></liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <!-- tests only: every sample kept and replayed to a reader that matches late (exact field checks) -->
    <data_writer profile_name="palm.test.keep_all">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>64</max_instances><max_samples_per_instance>64</max_samples_per_instance></resourceLimitsQos></topic>
      <!-- Fast DDS only: Cyclone's first (pre-emptive) ACKNACK carries count 0, which Fast DDS 2.9
           ignores, so a Cyclone reader that joins late gets the kept samples only at the writer's
           next heartbeat: 3.3 s with the default period of 3 s, 0.1-0.3 s with this one -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
      <qos>
        <!-- a write waits up to 5 s for room (a reader slowed by a loaded machine acks late): the
             tests on this profile check every sample's fields, not timing -->
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>5</sec><nanosec>0</nanosec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <!-- tests only: a writer that offers no deadline (incompatible with palm.cycle.*) -->
    <data_writer profile_name="palm.test.no_deadline">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration><announcement_period><sec>0</sec><nanosec>100000000</nanosec></announcement_period></liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <!-- per-cycle streams, every sample delivered (lockstep); deadline = 4 periods of 5 ms unless the node ties it to its period -->
    <data_reader profile_name="palm.cycle.reliable">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>20000000</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration></liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- per-cycle streams, newest sample wins (realtime) -->
    <data_reader profile_name="palm.cycle.best_effort">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>20000000</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration></liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- readers of the hot-standby streams: as palm.cycle.reliable, EXCLUSIVE ownership (only the strongest live writer's samples of each instance) -->
    <data_reader profile_name="palm.cycle.reliable.exclusive">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>20000000</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration></liveliness>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- readers of the hot-standby streams: as palm.cycle.best_effort, EXCLUSIVE ownership (only the strongest live writer's samples of each instance) -->
    <data_reader profile_name="palm.cycle.best_effort.exclusive">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>20000000</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration></liveliness>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- monitoring tools on the hot-standby streams: as palm.monitor, EXCLUSIVE ownership (they see the owner's samples) -->
    <data_reader profile_name="palm.monitor.exclusive">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- per-finger static facts: late joiners get every finger at once -->
    <data_reader profile_name="palm.descriptor">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration></liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- node health: a monitor that starts late sees the last report of each node -->
    <data_reader profile_name="palm.diagnostics">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration></liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- tests only: every sample kept and replayed to a reader that matches late (exact field checks) -->
    <data_reader profile_name="palm.test.keep_all">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>64</max_instances><max_samples_per_instance>64</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- tests only: a writer that offers no deadline (incompatible with palm.cycle.*) -->
    <data_reader profile_name="palm.test.no_deadline">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration></liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- monitoring tools: take whatever is offered (best effort, volatile, no deadline), newest sample -->
    <data_reader profile_name="palm.monitor">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>64</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- palm_record: as palm.monitor (best effort: a recorder never slows a writer down), but a
         history of 32 samples per instance, so that a listener delayed (a chunk compressed, the
         host loaded) takes every sample that came meanwhile instead of the newest only -->
    <data_reader profile_name="palm.record">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>64</max_instances><max_samples_per_instance>64</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <data_reader profile_name="palm.record.exclusive">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>64</max_instances><max_samples_per_instance>64</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
  </profiles>
</dds>
