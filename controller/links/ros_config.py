"""Configuration of the two ROS links (`ros2` on rclpy, `dds` on Cyclone DDS): one set of fields for both.

Defaults fit a Stretch 2 on stretch_ros2 (Humble) with vrpn_mocap: poses from PoseStamped topics on
sensor-data QoS in the ``world`` frame, the command type read from the subscriber on ``/stretch/cmd_vel``.
"""

from __future__ import annotations

from dataclasses import dataclass

from controller.links.ros_wire import (
    CMD_TYPES,
    DEFAULT_QOS,
    SENSOR_DATA_QOS,
    STRETCH_DRIVER,
    VRPN_MOCAP,
    QosSpec,
    dds_topic_name,
    ros_domain_id,
)
from controller.validation import check_choice, check_fields, check_int, ranged

SOURCES = ("tf", "topics")
RELIABILITY = ("reliable", "best_effort")
CMD_TYPE_CHOICES = ("auto", *CMD_TYPES)
# A URDF link name never starts like this, so the mocap body cannot collide with the driver's odom -> base_link.
DEFAULT_ROBOT_BODY = "mocap_stretch"


@dataclass(frozen=True)
class RosLinkConfig:
    """Where a ROS link finds poses and where it sends commands.

    Args:
        source: "topics" (PoseStamped, vrpn_mocap's output) or "tf" (``world_frame -> robot_frame`` on /tf).
        world_frame, robot_frame, human_frames: TF frame names; human ids are the frame names. The robot's
            mocap body is named so it cannot collide with ``base_link`` of the robot's own TF tree.
        robot_pose_topic, human_pose_topics: PoseStamped topics when ``source == "topics"``; human ids are
            ``human_1``, ``human_2``, ... in topic order.
        pose_frame_id: the ``header.frame_id`` every PoseStamped must carry (vrpn_mocap: ``world``); a pose
            in another frame is a fault.
        cmd_vel_topic: where the twist goes (Stretch: /stretch/cmd_vel).
        cmd_type: "auto" (the type the subscriber on the topic wants, read from the graph at start-up,
            Twist when none is there yet), "Twist" (stretch_ros2's Humble driver) or "TwistStamped".
        cmd_frame_id: header frame of a TwistStamped (the body frame).
        cmd_reliability, pose_reliability: QoS reliability of the command writer and the pose readers.
        qos_depth: history depth of the command writer; pose_qos_depth that of the pose readers.
        sample_hz: TF polling rate of the rclpy link (the mocap rate).
        node_name: name of the node (rclpy) or participant.
        velocity_interval: window of the velocity estimates (paper: 0.05 s).
        domain_id: DDS domain; None reads ``ROS_DOMAIN_ID`` (default 0).
        mode_topic, runstop_topic: the driver's mode (std_msgs/String) and runstop (std_msgs/Bool) topics.
        future_tolerance: how far (s) a stamp may lie ahead of this machine's clock before it is a fault.
        graph_wait: how long (s) start-up waits for the driver's subscription to read its type.
        shutdown_ack_timeout: how long (s) ``close`` waits for the final zero twist to be acknowledged.
    """

    source: str = "topics"
    world_frame: str = "map"
    robot_frame: str = DEFAULT_ROBOT_BODY
    human_frames: tuple[str, ...] = ("human_1",)
    robot_pose_topic: str = VRPN_MOCAP.topic_pattern.format(body="stretch")
    human_pose_topics: tuple[str, ...] = (VRPN_MOCAP.topic_pattern.format(body="human_1"),)
    pose_frame_id: str = VRPN_MOCAP.frame_id
    cmd_vel_topic: str = STRETCH_DRIVER.cmd_topic
    cmd_type: str = "auto"
    cmd_frame_id: str = "base_link"
    cmd_reliability: str = DEFAULT_QOS.reliability
    pose_reliability: str = SENSOR_DATA_QOS.reliability
    qos_depth: int = DEFAULT_QOS.depth
    pose_qos_depth: int = SENSOR_DATA_QOS.depth
    sample_hz: float = ranged(120.0, 1.0, 1000.0)
    node_name: str = "hallway_controller"
    velocity_interval: float = ranged(0.05, 0.005, 1.0)
    domain_id: int | None = None
    mode_topic: str = STRETCH_DRIVER.mode_topic
    runstop_topic: str = STRETCH_DRIVER.runstop_topic
    future_tolerance: float = ranged(0.05, 0.0, 1.0)
    graph_wait: float = ranged(1.0, 0.0, 30.0)
    shutdown_ack_timeout: float = ranged(0.5, 0.0, 10.0)

    def __post_init__(self) -> None:
        check_choice("source", self.source, SOURCES)
        check_choice("cmd_type", self.cmd_type, CMD_TYPE_CHOICES)
        for name in ("cmd_reliability", "pose_reliability"):
            check_choice(name, getattr(self, name), RELIABILITY)
        for name in ("qos_depth", "pose_qos_depth"):
            check_int(name, getattr(self, name), 1, 1000)
        check_fields(self)
        for name in ("cmd_vel_topic", "robot_pose_topic", "mode_topic", "runstop_topic"):
            try:
                dds_topic_name(getattr(self, name))
            except ValueError as exc:
                raise ValueError(f"{name}: {exc}") from None
        for topic in self.human_pose_topics:
            try:
                dds_topic_name(topic)
            except ValueError as exc:
                raise ValueError(f"human_pose_topics: {exc}") from None
        if not self.human_ids:
            raise ValueError("human_frames / human_pose_topics must name at least one person")
        if self.domain_id is not None:
            ros_domain_id(self.domain_id)

    @property
    def human_ids(self) -> tuple[str, ...]:
        if self.source == "tf":
            return tuple(self.human_frames)
        return tuple(f"human_{i + 1}" for i in range(len(self.human_pose_topics)))

    @property
    def pose_qos(self) -> QosSpec:
        return QosSpec(self.pose_reliability, "volatile", self.pose_qos_depth)

    @property
    def cmd_qos(self) -> QosSpec:
        return QosSpec(self.cmd_reliability, "volatile", self.qos_depth)

    def resolved_domain_id(self) -> int:
        return ros_domain_id(self.domain_id)
