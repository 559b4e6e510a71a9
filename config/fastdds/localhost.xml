<?xml version="1.0" encoding="UTF-8" ?>
<!--
  hpa: Fast DDS profile of LOCALHOST mode (the default; docs/security.md, docs/reliability.md).

  Applied by every node and tool of the suite through FASTRTPS_DEFAULT_PROFILES_FILE (and
  FASTDDS_DEFAULT_PROFILES_FILE) when ROS_AUTOMATIC_DISCOVERY_RANGE is LOCALHOST and the user
  has set neither a profiles file nor ROS_STATIC_PEERS (hpa_ros.discovery.loopback_transports).

  * Transport: UDP on the loopback interface only, with non-blocking sends. No socket is
    bound to 0.0.0.0 or a host address; discovery goes by unicast to the localhost peers
    (participants 0..31 of the domain), no multicast.
  * No shared-memory transport: a reader killed with SIGKILL leaves its shared-memory port
    holding buffers of the writers' segments until the port is found dead. With the rmw's
    own LOCALHOST transports (shared memory + UDP on every interface, 20 s lease) a guidance
    SIGKILL stalled the plant for 3 s; with this profile it did not (docs/reliability.md,
    scripts/kill_campaign.py). A datagram to a dead process's UDP port is dropped by the
    kernel, and non_blocking_send never lets a full socket buffer block a publisher.
  * Liveliness: a participant that dies without saying goodbye (SIGKILL) is removed after
    leaseDuration (2 s; Fast DDS's default is 20 s), announced every 0.5 s.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>hpa_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <non_blocking_send>true</non_blocking_send>
        <!-- discovery by unicast to the localhost peers: participants 0..31 of the domain -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="hpa_localhost" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>hpa_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>2</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <nanosec>500000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
