<?xml version="1.0" encoding="UTF-8" ?>
<!--
  hpa: Fast DDS profile of LOCALHOST mode (the default; docs/security.md).

  Applied by every node and tool of the suite through FASTDDS_DEFAULT_PROFILES_FILE when
  ROS_AUTOMATIC_DISCOVERY_RANGE is LOCALHOST and the user has not set a profiles file of
  their own (hpa_ros.discovery). It restricts DDS to shared memory and UDP on the loopback
  interface: no socket is bound to 0.0.0.0 or a host address, and discovery goes to the
  localhost peers only (no multicast).

  Liveliness: a participant that dies without saying goodbye (SIGKILL) is removed after
  leaseDuration; it is announced every leaseAnnouncement.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>hpa_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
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
          <transport_id>hpa_shm</transport_id>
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
