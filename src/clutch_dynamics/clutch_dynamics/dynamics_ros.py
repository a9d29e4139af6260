"""ROS message mapping of the dynamics node: DynamicsSample -> DrivelineState / ClutchContact.

The fields map 1:1 (docs/architecture.md); stamps are integer nanoseconds of simulation time.
"""
from builtin_interfaces.msg import Time
from clutch_msgs.msg import ClutchContact, DrivelineState
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

NS_PER_S = 1_000_000_000

#: lockstep topics (docs/architecture.md): RELIABLE, KEEP_LAST 1000, VOLATILE; used in both
#: time modes so that every subscriber QoS of the suite matches.
LOCKSTEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)


def time_msg(stamp_ns):
    sec, nanosec = divmod(stamp_ns, NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def stamp_ns(header):
    """Integer nanoseconds of a std_msgs/Header stamp."""
    return header.stamp.sec * NS_PER_S + header.stamp.nanosec


def driveline_state_msg(sample, stamp):
    msg = DrivelineState()
    msg.header.stamp = time_msg(stamp)
    msg.inertia_names = list(sample.names)
    msg.angle = sample.angle.tolist()
    msg.angular_velocity = sample.omega.tolist()
    msg.angular_acceleration = sample.alpha.tolist()
    msg.engine_torque = sample.engine_torque
    msg.resistive_torque = sample.resistive_torque
    msg.vehicle_speed = sample.vehicle_speed
    return msg


def clutch_contact_msg(sample, stamp):
    msg = ClutchContact()
    msg.header.stamp = time_msg(stamp)
    msg.state = int(sample.mode)
    msg.friction_torque = sample.friction_torque
    msg.flywheel_speed = sample.flywheel_speed
    msg.disc_speed = sample.disc_speed
    msg.slip_speed = sample.slip_speed
    msg.sliding_speed = sample.sliding_speed
    msg.friction_coefficient = sample.friction_coefficient
    msg.clamp_load = sample.clamp_load
    msg.lining_temperature = sample.lining_temperature
    msg.friction_power = sample.friction_power
    msg.friction_work = sample.friction_work
    msg.lining = sample.lining
    return msg
