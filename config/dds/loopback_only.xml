<?xml version="1.0" encoding="UTF-8" ?>
<!--
  drillriser_ros: Fast DDS profile that keeps every DDS socket on loopback (127.0.0.1).

  Selected by the Makefile for `make test`, `make demo` and CI (.ci/run), together with
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (the project's rule; rmw's LOCALHOST mode still
  opens two ephemeral sending sockets on 0.0.0.0 and on the machine's address, every
  receiving socket is on 127.0.0.1). See docs/deployment.md ("Listen only where asked") for
  the reasons and for a rig.

  * one UDPv4 transport, allowed on 127.0.0.1 only (interfaceWhiteList), no built-in
    transports: nothing binds 0.0.0.0 or a network interface;
  * shared memory for large samples between processes on this host (no sockets);
  * discovery by unicast to 127.0.0.1 (initial peers: participant ports 0..31 of the
    domain), no multicast.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>drillriser_loopback_udpv4</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>drillriser_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="drillriser_loopback_only" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>drillriser_loopback_udpv4</transport_id>
          <transport_id>drillriser_shm</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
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
  </profiles>
</dds>
