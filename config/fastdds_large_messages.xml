<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile for LiDAR clouds and camera images on one machine.
     Shared memory with an 8 MiB segment (the default 512 KiB loses a third of 1.2 MB clouds
     under best effort) plus UDPv4 limited to loopback; builtin transports off so the small
     default segment is not used. Set FASTRTPS_DEFAULT_PROFILES_FILE to this file. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>crossmodal_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>crossmodal_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="crossmodal_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>crossmodal_shm</transport_id>
          <transport_id>crossmodal_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
