"""The Fast DDS profile a process of the suite names (clutch_common.fast_dds_profile): on
localhost, rmw_fastrtps's own set-up with a longer shared-memory watchdog; with
CLUTCH_USER_DATA_TRANSPORT=udp, user data over UDPv4; never when the user chose a profile,
another middleware or static peers; and a child decides from its own environment."""
import xml.etree.ElementTree as ElementTree

from clutch_common import fast_dds_profile as profile

NS = {'dds': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def parsed(path):
    return ElementTree.parse(path).getroot()


def test_localhost_gets_rmws_localhost_set_up_with_the_longer_watchdog(tmp_path):
    environ = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    path = profile.apply(environ, tmp_path)
    assert environ['FASTRTPS_DEFAULT_PROFILES_FILE'] == path
    # rmw leaves the transports to the profile
    assert environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'
    root = parsed(path)
    shm, udp = root.findall('.//dds:transport_descriptor', NS)
    assert shm.find('dds:type', NS).text == 'SHM'
    watchdog_ms = int(shm.find('dds:healthy_check_timeout_ms', NS).text)
    assert watchdog_ms == profile.SHM_HEALTHY_CHECK_TIMEOUT_MS > 1000      # Fast DDS's default
    assert udp.find('dds:type', NS).text == 'UDPv4'
    assert udp.find('dds:maxInitialPeersRange', NS).text == '32'
    rtps = root.find('.//dds:participant/dds:rtps', NS)
    assert rtps.find('dds:useBuiltinTransports', NS).text == 'false'
    assert [t.text for t in rtps.findall('dds:userTransports/dds:transport_id', NS)] == [
        shm.find('dds:transport_id', NS).text, udp.find('dds:transport_id', NS).text]
    assert rtps.find('.//dds:initialPeersList//dds:address', NS).text == '127.0.0.1'
    # a unicast metatraffic locator: no multicast one
    assert rtps.find('dds:builtin/dds:metatrafficUnicastLocatorList', NS) is not None
    assert rtps.find('dds:defaultUnicastLocatorList', NS) is None


def test_user_data_over_udp_alone_and_on_localhost(tmp_path):
    alone = {'CLUTCH_USER_DATA_TRANSPORT': 'udp', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}
    root = parsed(profile.apply(alone, tmp_path))
    assert alone['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'
    assert root.find('.//dds:transport_descriptors', NS) is None
    assert root.find('.//dds:defaultUnicastLocatorList/dds:locator/dds:udpv4', NS) is not None
    both = {'CLUTCH_USER_DATA_TRANSPORT': 'udp', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    root = parsed(profile.apply(both, tmp_path))
    assert root.find('.//dds:transport_descriptors', NS) is not None
    assert root.find('.//dds:defaultUnicastLocatorList', NS) is not None


def test_nothing_is_named_where_the_user_decided_or_rmw_has_to(tmp_path):
    for environ in ({},                                                   # rmw's default
                    {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'},
                    {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'ROS_STATIC_PEERS': '10.0.0.2'},
                    {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                     'FASTDDS_DEFAULT_PROFILES_FILE': '/etc/my_profile.xml'},
                    {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                     'CLUTCH_USER_DATA_TRANSPORT': 'udp',
                     'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'}):
        before = dict(environ)
        assert profile.apply(environ, tmp_path) is None
        assert environ == before
    assert list(tmp_path.iterdir()) == []


def test_a_child_decides_from_its_own_environment(tmp_path):
    parent = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    path = profile.apply(parent, tmp_path)
    inherited = dict(parent)
    assert profile.apply(inherited, tmp_path) == path and inherited == parent
    subnet = dict(parent, ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET')      # a rig opened on purpose
    assert profile.apply(subnet, tmp_path) is None
    assert subnet == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}
    peers = dict(parent, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_STATIC_PEERS='10.0.0.2')
    assert profile.apply(peers, tmp_path) is None
    assert peers == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'ROS_STATIC_PEERS': '10.0.0.2'}
    own = dict(parent, FASTRTPS_DEFAULT_PROFILES_FILE='/etc/my_profile.xml')
    assert profile.apply(own, tmp_path) is None
    assert own == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                   'FASTRTPS_DEFAULT_PROFILES_FILE': '/etc/my_profile.xml'}


def test_the_profile_file_is_named_by_its_content_and_rewritten_when_it_differs(tmp_path):
    first = profile.profile_file('<a/>', tmp_path)
    assert profile.profile_file('<a/>', tmp_path) == first and first.read_text() == '<a/>'
    assert profile.profile_file('<b/>', tmp_path) != first
    first.write_text('truncated')
    assert profile.profile_file('<a/>', tmp_path).read_text() == '<a/>'
    assert sorted(p.suffix for p in tmp_path.iterdir()) == ['.xml', '.xml']     # no partial left
