"""The ROS 2 link: message conversions and the pose tracker without ROS; the node itself where rclpy exists."""

import dataclasses
import importlib
import importlib.util
import math
import sys
import time

import pytest

from controller.links import LinkUnavailableError, make_link
from controller.links.ros2 import ROS_SETUP_HINT, Ros2Config, python_mismatch_hint, rclpy_builds
from controller.links.ros2_msgs import (
    fill_twist_stamped,
    pose2d_from_pose_stamped,
    pose2d_from_transform,
    quaternion_from_yaw,
    seconds_to_stamp,
    stamp_to_seconds,
    yaw_from_quaternion,
)
from controller.types import Command
from tests.controller.rclpy_standins import message_classes

HAVE_RCLPY = importlib.util.find_spec("rclpy") is not None
NO_ROS = "rclpy is not importable: source /opt/ros/<distro>/setup.bash to run the ROS 2 node tests"


# Humble's message classes, generated from their definitions with rclpy's typed fields.
MSG = message_classes("humble")
Time = MSG["builtin_interfaces/msg/Time"]
Header = MSG["std_msgs/msg/Header"]
Vector3, Point = MSG["geometry_msgs/msg/Vector3"], MSG["geometry_msgs/msg/Point"]
Quaternion, Pose, PoseStamped = (MSG[f"geometry_msgs/msg/{n}"] for n in ("Quaternion", "Pose", "PoseStamped"))
Twist, TwistStamped = MSG["geometry_msgs/msg/Twist"], MSG["geometry_msgs/msg/TwistStamped"]
Transform, TransformStamped = MSG["geometry_msgs/msg/Transform"], MSG["geometry_msgs/msg/TransformStamped"]


def _quaternion(yaw: float):
    return Quaternion(**dict(zip("xyzw", quaternion_from_yaw(yaw), strict=True)))


@pytest.mark.parametrize("yaw", [0.0, 0.3, -1.2, math.pi / 2, -math.pi / 2, 3.0, -3.0, math.pi])
def test_quaternion_yaw_round_trip(yaw):
    q = quaternion_from_yaw(yaw)
    assert math.isclose(sum(c * c for c in q), 1.0)
    assert yaw_from_quaternion(*q) == pytest.approx(yaw, abs=1e-12)


def test_yaw_wraps_and_ignores_scale():
    assert yaw_from_quaternion(*quaternion_from_yaw(2 * math.pi + 0.5)) == pytest.approx(0.5)
    x, y, z, w = quaternion_from_yaw(-0.7)
    assert yaw_from_quaternion(3 * x, 3 * y, 3 * z, 3 * w) == pytest.approx(-0.7)
    assert yaw_from_quaternion(*quaternion_from_yaw(-math.pi)) == pytest.approx(math.pi)  # (-pi, pi]


def test_yaw_of_a_tilted_marker_set_is_its_heading():
    # 90 deg heading, then a 10 deg roll about the body x axis: q = q_yaw * q_roll
    cy, sy = math.cos(math.pi / 4), math.sin(math.pi / 4)
    cr, sr = math.cos(math.radians(5)), math.sin(math.radians(5))
    q = (cy * sr, sy * sr, sy * cr, cy * cr)
    assert yaw_from_quaternion(*q) == pytest.approx(math.pi / 2, abs=1e-9)


@pytest.mark.parametrize("bad", [(0.0, 0.0, 0.0, 0.0), (math.nan, 0.0, 0.0, 1.0), (0.0, 0.0, math.inf, 1.0)])
def test_degenerate_quaternion_is_refused(bad):
    with pytest.raises(ValueError, match="quaternion"):
        yaw_from_quaternion(*bad)


def test_stamps_convert_both_ways_with_nanosecond_range():
    assert seconds_to_stamp(12.25) == (12, 250_000_000)
    assert seconds_to_stamp(0.9999999999) == (1, 0)
    sec, ns = seconds_to_stamp(1_700_000_000.123456789)
    assert 0 <= ns < 1_000_000_000
    assert stamp_to_seconds(Time(sec=sec, nanosec=ns)) == pytest.approx(1_700_000_000.123456789, abs=1e-6)
    assert stamp_to_seconds(Time(sec=3, nanosec=500_000_000)) == 3.5
    with pytest.raises(ValueError, match="seconds"):
        seconds_to_stamp(-1.0)


def test_twist_stamped_is_filled_as_the_base_expects():
    msg = TwistStamped(twist=Twist(linear=Vector3(x=9.0, y=9.0, z=9.0), angular=Vector3(x=9.0, y=9.0, z=9.0)))
    fill_twist_stamped(msg, Command(0.25, -0.8), (42, 5), "base_link")
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id) == (42, 5, "base_link")
    assert (msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z) == (0.25, 0.0, 0.0)
    assert (msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z) == (0.0, 0.0, -0.8)
    assert all(isinstance(v, float) for v in (msg.twist.linear.x, msg.twist.angular.z))


def test_pose_messages_to_planar_poses():
    ps = PoseStamped(
        header=Header(stamp=Time(sec=10, nanosec=500_000_000), frame_id="map"),
        pose=Pose(position=Point(x=1.0, y=-2.0, z=1.7), orientation=_quaternion(1.0)),
    )
    assert pose2d_from_pose_stamped(ps) == pytest.approx((10.5, 1.0, -2.0, 1.0))
    tf = TransformStamped(
        header=Header(stamp=Time(sec=11, nanosec=0), frame_id="map"),
        child_frame_id="human_1",
        transform=Transform(translation=Vector3(x=0.3, y=2.5, z=1.8), rotation=_quaternion(1.0)),
    )
    assert pose2d_from_transform(tf) == pytest.approx((11.0, 0.3, 2.5, 1.0))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("source", "udp"),
        ("cmd_reliability", "sometimes"),
        ("qos_depth", 0),
        ("sample_hz", 0.0),
        ("cmd_vel_topic", ""),
        ("cmd_vel_topic", "stretch/cmd_vel"),
        ("cmd_type", "Twist2"),
        ("domain_id", 300),
        ("future_tolerance", -1.0),
    ],
)
def test_bad_ros2_config_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        Ros2Config(**{field: value})


def test_human_ids_follow_the_pose_source():
    assert Ros2Config(source="tf", human_frames=("human_1", "human_2")).human_ids == ("human_1", "human_2")
    topics = Ros2Config(source="topics", human_pose_topics=("/a/pose", "/b/pose"))
    assert topics.human_ids == ("human_1", "human_2")


def test_without_ros_the_module_imports_and_the_link_says_how_to_source_ros(monkeypatch):
    import controller.links.ros2 as ros2

    monkeypatch.setitem(sys.modules, "rclpy", None)  # any `import rclpy` now fails, as on a machine without ROS
    importlib.reload(ros2)  # so the module must not import rclpy at import time
    with pytest.raises(LinkUnavailableError) as err:
        make_link("ros2")
    assert "source /opt/ros/<distro>/setup.bash" in str(err.value)
    assert str(err.value) == ROS_SETUP_HINT


def test_a_sourced_rclpy_built_for_another_python_is_named_with_the_fix(tmp_path, monkeypatch):
    # What `source /opt/ros/humble/setup.bash` puts on the path, seen from this interpreter.
    site = tmp_path / "opt" / "ros" / "humble" / "lib" / "python3.10" / "site-packages"
    package = site / "rclpy"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("from rclpy import _rclpy_pybind11  # noqa\n")
    (package / "_rclpy_pybind11.cpython-310-x86_64-linux-gnu.so").write_bytes(b"")
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.delitem(sys.modules, "rclpy", raising=False)
    assert rclpy_builds([str(site)]) == [(str(package), "3.10")]
    with pytest.raises(LinkUnavailableError) as err:
        make_link("ros2")
    running = f"{sys.version_info.major}.{sys.version_info.minor}"
    message = str(err.value)
    assert f"ROS 2 Humble's rclpy ({package}) is built for Python 3.10, but hallway runs on Python {running}" in message
    assert "python3.10 -m venv --system-site-packages .venv" in message


def test_no_version_hint_when_an_rclpy_for_this_python_is_there():
    assert python_mismatch_hint([("/a/rclpy", "3.11"), ("/b/rclpy", "3.10")], running="3.11") is None
    assert python_mismatch_hint([], running="3.11") is None
    assert "Jazzy" in python_mismatch_hint([("/opt/ros/jazzy/rclpy", "3.12")], running="3.11")


# ------------------------------------------------------------------------------------------ node tests
def _wait(predicate, timeout=5.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return False


@pytest.mark.ros2
@pytest.mark.skipif(not HAVE_RCLPY, reason=NO_ROS)
def test_node_reads_pose_topics_and_publishes_twist_stamped():
    import rclpy
    from geometry_msgs.msg import PoseStamped as RosPoseStamped
    from geometry_msgs.msg import TwistStamped as RosTwistStamped
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    config = Ros2Config(
        source="topics",
        robot_pose_topic="/test_mocap/robot",
        human_pose_topics=("/test_mocap/human_1",),
        cmd_vel_topic="/test_stretch/cmd_vel",
        cmd_type="TwistStamped",
        pose_frame_id="map",
        pose_reliability="reliable",
        node_name="hallway_link_under_test",
    )
    link = make_link("ros2", **dataclasses.asdict(config))
    ctx = Context()
    rclpy.init(context=ctx)
    peer = rclpy.create_node("hallway_test_peer", context=ctx)
    received = []
    peer.create_subscription(RosTwistStamped, "/test_stretch/cmd_vel", received.append, 10)
    robot_pub = peer.create_publisher(RosPoseStamped, "/test_mocap/robot", 10)
    human_pub = peer.create_publisher(RosPoseStamped, "/test_mocap/human_1", 10)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(peer)
    try:

        def publish(pub, x, y, yaw):
            msg = RosPoseStamped()
            msg.header.stamp = peer.get_clock().now().to_msg()
            msg.header.frame_id = "map"
            msg.pose.position.x, msg.pose.position.y = x, y
            qx, qy, qz, qw = quaternion_from_yaw(yaw)
            msg.pose.orientation.x, msg.pose.orientation.y = qx, qy
            msg.pose.orientation.z, msg.pose.orientation.w = qz, qw
            pub.publish(msg)

        def fresh():
            publish(robot_pub, 0.1, -1.5, 1.0)
            publish(human_pub, 0.0, 2.5, -1.5)
            executor.spin_once(timeout_sec=0.01)
            obs = link.read()
            return obs.robot_age < 0.25 and obs.humans[0].age < 0.25

        assert _wait(fresh), "poses never arrived"
        obs = link.read()
        assert obs.robot.x == pytest.approx(0.1) and obs.robot.yaw == pytest.approx(1.0)
        assert obs.humans[0].id == "human_1" and obs.humans[0].y == pytest.approx(2.5)
        assert link.drain_pose_samples()

        def got_twist():
            link.send(Command(0.2, -0.4))
            executor.spin_once(timeout_sec=0.05)
            return bool(received)

        assert _wait(got_twist), "no TwistStamped arrived"
        msg = received[-1]
        assert (msg.twist.linear.x, msg.twist.angular.z, msg.header.frame_id) == (0.2, -0.4, "base_link")
    finally:
        link.close()
        executor.shutdown()
        peer.destroy_node()
        ctx.try_shutdown()


@pytest.mark.ros2
@pytest.mark.skipif(not HAVE_RCLPY, reason=NO_ROS)
def test_node_reads_poses_from_tf():
    import rclpy
    from geometry_msgs.msg import TransformStamped as RosTransformStamped
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from tf2_ros import TransformBroadcaster

    link = make_link("ros2", source="tf", human_frames=("human_1",), node_name="hallway_tf_under_test", graph_wait=0.0)
    ctx = Context()
    rclpy.init(context=ctx)
    peer = rclpy.create_node("hallway_tf_peer", context=ctx)
    broadcaster = TransformBroadcaster(peer)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(peer)
    try:

        def broadcast():
            now = peer.get_clock().now().to_msg()
            out = []
            for child, (x, y, yaw) in (("mocap_stretch", (0.0, -1.5, 1.57)), ("human_1", (0.2, 2.4, -1.57))):
                tf = RosTransformStamped()
                tf.header.stamp, tf.header.frame_id, tf.child_frame_id = now, "map", child
                tf.transform.translation.x, tf.transform.translation.y = x, y
                qx, qy, qz, qw = quaternion_from_yaw(yaw)
                tf.transform.rotation.x, tf.transform.rotation.y = qx, qy
                tf.transform.rotation.z, tf.transform.rotation.w = qz, qw
                out.append(tf)
            broadcaster.sendTransform(out)
            executor.spin_once(timeout_sec=0.01)
            obs = link.read()
            return obs.robot_age < 0.25 and obs.humans[0].age < 0.25

        assert _wait(broadcast), "TF never arrived"
        obs = link.read()
        assert obs.robot.y == pytest.approx(-1.5) and obs.humans[0].x == pytest.approx(0.2)
    finally:
        link.close()
        executor.shutdown()
        peer.destroy_node()
        ctx.try_shutdown()
