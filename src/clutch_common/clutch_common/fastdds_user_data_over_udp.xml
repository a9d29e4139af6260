<?xml version="1.0" encoding="UTF-8"?>
<!-- The Fast DDS profile of CLUTCH_USER_DATA_TRANSPORT=udp (clutch_common.middleware): the
     participant's user data is announced on UDPv4 only, never on a shared-memory port.
     Discovery, the transports and everything else stay as rmw_fastrtps sets them. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="clutch_hil_user_data_over_udp" is_default_profile="true">
      <rtps>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4/>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
