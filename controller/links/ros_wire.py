"""ROS 2's conventions on the DDS wire, as plain data: topic and type names, QoS profiles, the Stretch driver.

A ROS 2 node on ``rmw_cyclonedds_cpp`` (or Fast DDS) maps its graph onto DDS like this: the ROS topic
``/stretch/cmd_vel`` is the DDS topic ``rt/stretch/cmd_vel``; the message ``geometry_msgs/msg/Twist`` is the
DDS type ``geometry_msgs::msg::dds_::Twist_`` serialised as plain (XCDR1) CDR; the domain id comes from
``ROS_DOMAIN_ID``. Any DDS participant that uses the same names and compatible QoS is an ordinary peer.

Nothing here imports rclpy or cyclonedds: both ROS links and their conformance tests read it.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

from controller.validation import check_int

TOPIC_PREFIX = "rt"
MAX_DOMAIN_ID = 232  # the largest id whose RTPS ports stay below 65535 with ROS 2's default port mapping

_TOPIC = re.compile(r"^/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$")
_TYPE = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)/(msg|srv)/([A-Z][A-Za-z0-9]*)$")


def dds_topic_name(ros_topic: str) -> str:
    """DDS topic of a fully qualified ROS 2 topic: ``/stretch/cmd_vel`` -> ``rt/stretch/cmd_vel``."""
    if not isinstance(ros_topic, str) or not ros_topic.startswith("/") or not _TOPIC.match(ros_topic):
        raise ValueError(f"topic must be an absolute ROS 2 topic name such as /stretch/cmd_vel, got {ros_topic!r}")
    return TOPIC_PREFIX + ros_topic


def ros_topic_name(dds_topic: str) -> str | None:
    """The ROS 2 topic behind a DDS topic, or None for a DDS topic that is no ROS topic."""
    if not dds_topic.startswith(TOPIC_PREFIX + "/"):
        return None
    return dds_topic[len(TOPIC_PREFIX) :]


def dds_type_name(ros_type: str) -> str:
    """DDS type of a ROS 2 interface: ``geometry_msgs/msg/Twist`` -> ``geometry_msgs::msg::dds_::Twist_``."""
    match = _TYPE.match(ros_type) if isinstance(ros_type, str) else None
    if match is None:
        raise ValueError(f"type must be a ROS 2 interface name such as geometry_msgs/msg/Twist, got {ros_type!r}")
    package, kind, name = match.groups()
    return f"{package}::{kind}::dds_::{name}_"


def ros_type_name(dds_type: str) -> str | None:
    """The ROS 2 interface behind a DDS type name, or None when it follows no ROS convention."""
    match = re.match(r"^([A-Za-z][A-Za-z0-9_]*)::(msg|srv)::dds_::([A-Z][A-Za-z0-9]*)_$", dds_type)
    return None if match is None else "{}/{}/{}".format(*match.groups())


def ros_domain_id(value: int | None = None, environ: dict[str, str] | None = None) -> int:
    """The domain to join: ``value`` when given, else ``ROS_DOMAIN_ID``, else 0 (ROS 2's default)."""
    if value is None:
        raw = (os.environ if environ is None else environ).get("ROS_DOMAIN_ID", "").strip()
        if not raw:
            return 0
        try:
            value = int(raw)
        except ValueError as exc:
            raise ValueError(f"ROS_DOMAIN_ID must be an integer in [0, {MAX_DOMAIN_ID}], got {raw!r}") from exc
    check_int("domain_id", value, 0, MAX_DOMAIN_ID)
    return value


# ROS 2 interface names of every message the links and the simulated robot exchange.
TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
STRING = "std_msgs/msg/String"
BOOL = "std_msgs/msg/Bool"
CMD_TYPES = {"Twist": TWIST, "TwistStamped": TWIST_STAMPED}


@dataclass(frozen=True)
class QosSpec:
    """The QoS policies that decide whether a ROS 2 publisher and subscriber connect."""

    reliability: str  # "reliable" | "best_effort"
    durability: str  # "volatile" | "transient_local"
    depth: int  # KEEP_LAST history depth

    def serves(self, reader: QosSpec) -> bool:
        """True when a writer with this QoS connects to ``reader`` (DDS request/offer rules)."""
        reliable_ok = self.reliability == "reliable" or reader.reliability == "best_effort"
        durable_ok = self.durability == "transient_local" or reader.durability == "volatile"
        return reliable_ok and durable_ok


# rclpy's named profiles (rclpy.qos / rmw_qos_profiles.h) and tf2_ros's, as ROS 2 Humble and Jazzy define them.
DEFAULT_QOS = QosSpec("reliable", "volatile", 10)  # QoSProfile(depth=10) / qos_profile_system_default
SENSOR_DATA_QOS = QosSpec("best_effort", "volatile", 5)  # qos_profile_sensor_data
TF_QOS = QosSpec("reliable", "volatile", 100)  # tf2_ros DynamicBroadcasterQoS / DynamicListenerQoS
TF_STATIC_QOS = QosSpec("reliable", "transient_local", 1)  # tf2_ros StaticBroadcasterQoS


@dataclass(frozen=True)
class StretchDriverInterface:
    """What stretch_ros2's ``stretch_driver`` (Humble) offers a base controller, as fixture data.

    It subscribes ``cmd_vel`` (remapped to ``/stretch/cmd_vel`` by ``stretch_driver.launch.py``) as plain
    ``Twist`` with depth 1, acts on it only in navigation mode, and zeroes the base when no twist arrived
    for ``timeout_s`` (its ``timeout`` parameter). It publishes its mode (``std_msgs/String``) and runstop
    state (``std_msgs/Bool``) with depth 1 on every loop, and enters navigation mode by the launch argument
    ``mode:=navigation`` or the ``/switch_to_navigation_mode`` service (``std_srvs/srv/Trigger``).
    """

    cmd_topic: str = "/stretch/cmd_vel"
    cmd_type: str = TWIST
    cmd_qos: QosSpec = QosSpec("reliable", "volatile", 1)
    mode_topic: str = "/mode"
    runstop_topic: str = "/is_runstopped"
    status_qos: QosSpec = QosSpec("reliable", "volatile", 1)
    navigation_mode: str = "navigation"
    modes: tuple[str, ...] = ("position", "navigation", "trajectory", "homing", "stowing", "runstopped")
    navigation_service: str = "/switch_to_navigation_mode"
    navigation_service_type: str = "std_srvs/srv/Trigger"
    timeout_s: float = 0.5

    @property
    def navigation_command(self) -> str:
        return f"ros2 service call {self.navigation_service} {self.navigation_service_type}"


STRETCH_DRIVER = StretchDriverInterface()


@dataclass(frozen=True)
class VrpnMocapInterface:
    """What vrpn_mocap (the ROS 2 VRPN client for OptiTrack / Vicon) publishes, as fixture data.

    One ``geometry_msgs/PoseStamped`` topic per rigid body, ``/vrpn_mocap/<body>/pose``, with
    ``header.frame_id`` from its ``frame_id`` parameter (default ``world``), stamped with the bridge host's
    clock, on sensor-data QoS (best effort, depth 5) unless ``sensor_data_qos`` is false.
    """

    topic_pattern: str = "/vrpn_mocap/{body}/pose"
    msg_type: str = POSE_STAMPED
    frame_id: str = "world"
    qos: QosSpec = SENSOR_DATA_QOS


VRPN_MOCAP = VrpnMocapInterface()
