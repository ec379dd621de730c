<?xml version="1.0" encoding="UTF-8" ?>
<!--
  NeuroServo QoS profiles (Fast DDS 2.9). Every service loads this file (or the one named by
  - -dds-profiles / NEUROSERVO_DDS_PROFILES) and picks a participant profile and one profile per
  writer and reader. Topics and their profiles:
    rig/frames            frames       reliable, volatile, async (large: 2 images); the writer
                                      keeps the last 16 (0.5 s at 30 fps: a recorder's start-up
                                      stall lost 1-2 full-resolution frames with 4), readers 4
    rig/truth             state
    v1/state vh/distance  state        reliable, keep last 8
    pfc/prediction/member member      state + liveliness: manual by topic, lease 2 s, so
                                      pfc_summary notices a member that died (SIGKILL: no
                                      goodbye) within 2 s
    pfc/prediction        state
    pfc/torque cerebellum/torque gateway/command  control  reliable, keep last 16
    task/goal             latched      reliable, transient local, keep last 1 (late joiners get it)
    health                latched
  Every writer heartbeats every 100 ms (Fast DDS default: 3 s), so a lost sample is repaired fast.
  Participant profiles:
    neuroservo  shared memory (64 MiB segment, for full-resolution frames) + UDPv4 on all interfaces
    loopback    the same, UDPv4 restricted to 127.0.0.1 (tests, single-host runs)
    lan         between hosts (docs/hosts.md): UDPv4 only (no shared memory: services on other hosts,
                or in other network namespaces of one machine, which share /dev/shm, must go over
                the network), 8 MiB socket buffers, SIMPLE discovery by multicast (239.255.0.1,
                TTL 1: one LAN). Honours ROS_DISCOVERY_SERVER (Fast DDS turns a SIMPLE participant
                into a client of those servers), for networks without multicast.
    lan_client  lan as a discovery-server CLIENT of server 0 (`fastdds discovery -i 0`) at
                10.231.0.1:11811, host h1 of `scripts/hosts up` (deploy/hosts/discovery.yaml runs it
                there); edit the address for your network, or use lan + ROS_DISCOVERY_SERVER.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>shm_large</transport_id>
        <type>SHM</type>
        <segment_size>67108864</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>udp_any</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>udp_loopback</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <!-- Between hosts: every interface, buffers of 8 MiB (the kernel caps them at
           net.core.rmem_max / wmem_max: scripts/hosts raises those, docs/hosts.md says so for real
           hosts). maxMessageSize stays the default 65500: larger samples go out as fragments of
           that size, each cut into IP fragments on a 1500-byte MTU. -->
      <transport_descriptor>
        <transport_id>udp_lan</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>8388608</sendBufferSize>
        <receiveBufferSize>8388608</receiveBufferSize>
        <TTL>1</TTL>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="neuroservo" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>shm_large</transport_id>
          <transport_id>udp_any</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="loopback">
      <rtps>
        <userTransports>
          <transport_id>shm_large</transport_id>
          <transport_id>udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="lan">
      <rtps>
        <userTransports>
          <transport_id>udp_lan</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="lan_client">
      <rtps>
        <userTransports>
          <transport_id>udp_lan</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <!-- server id 0: fastdds discovery -i 0 (the prefix is Fast DDS's for that id) -->
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>10.231.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <data_writer profile_name="frames">
      <!-- data sharing off: SHM transport still carries local traffic -->
      <!-- 16, not 4: on an idle host `neuroservo record` lost 1-2 of 600 full-resolution frame
           pairs at 30 fps in one burst 1.5 s after its start with 4, none with 16
           (bench/recording/results.txt, G); 16 x 10 MB of history at full resolution -->
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos></topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
      </qos>
      <!-- heartbeat every 100 ms (default 3 s): a sample lost while discovery is still one-sided
           is repaired within a step instead of stalling the lockstep loop for seconds -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="frames">
      <!-- data sharing off: SHM transport still carries local traffic -->
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="state">
      <!-- data sharing off: SHM transport still carries local traffic -->
      <topic><historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos></topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
      </qos>
      <!-- heartbeat every 100 ms (default 3 s): a sample lost while discovery is still one-sided
           is repaired within a step instead of stalling the lockstep loop for seconds -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="state">
      <!-- data sharing off: SHM transport still carries local traffic -->
      <topic><historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos></topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
      </qos>
    </data_reader>

    <!-- pfc/prediction/member: "state" + liveliness MANUAL_BY_TOPIC with a 2 s lease. Each
         member's write asserts it, and the member asserts it every 0.5 s while it has nothing to
         write and a vh/distance writer is matched (dds::Writer::assert_liveliness): alive once it
         can answer. pfc_summary counts the member writers alive
         (on_liveliness_changed) and stops waiting for a dead member's rounds. Not AUTOMATIC: in
         Fast DDS 2.9.1 a reader asserts every automatic writer whenever any participant's
         liveliness message arrives, so a killed member stays "alive" while another member lives,
         until the participant lease (20 s) ends (fixed upstream in Fast-DDS#4501, 2024). The
         reader's lease must be >= the writer's. -->
    <data_writer profile_name="member">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos></topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="member">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos></topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
    </data_reader>

    <data_writer profile_name="control">
      <!-- data sharing off: SHM transport still carries local traffic -->
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos></topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
      </qos>
      <!-- heartbeat every 100 ms (default 3 s): a sample lost while discovery is still one-sided
           is repaired within a step instead of stalling the lockstep loop for seconds -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="control">
      <!-- data sharing off: SHM transport still carries local traffic -->
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos></topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
      </qos>
    </data_reader>

    <data_writer profile_name="latched">
      <!-- data sharing off: SHM transport still carries local traffic -->
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <!-- heartbeat every 100 ms (default 3 s): a sample lost while discovery is still one-sided
           is repaired within a step instead of stalling the lockstep loop for seconds -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="latched">
      <!-- data sharing off: SHM transport still carries local traffic -->
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
  </profiles>
</dds>
