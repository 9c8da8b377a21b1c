"""hetform_msgs messages cross a DDS domain in-process and between two processes."""
import os
import subprocess
import sys
import textwrap

from rclpy.node import Node

from hetform_bringup.testing import wait_for
from hetform_msgs.msg import RelativePose


def test_two_nodes_in_one_executor(ros_context, executor):
    talker = Node("talker", context=ros_context)
    listener = Node("listener", context=ros_context)
    got = []
    listener.create_subscription(RelativePose, "/agent_1/neighbors/agent_0/relative_pose", got.append, 10)
    pub = talker.create_publisher(RelativePose, "/agent_1/neighbors/agent_0/relative_pose", 10)
    executor.add_node(talker)
    executor.add_node(listener)
    assert wait_for(lambda: pub.get_subscription_count() == 1, 5)
    pub.publish(RelativePose(observer_id=1, target_id=0, dx=1.0, dy=-2.0, dtheta=0.5))
    assert wait_for(lambda: got, 5)
    assert (got[0].observer_id, got[0].dx, got[0].dy, got[0].dtheta) == (1, 1.0, -2.0, 0.5)


PUBLISHER = textwrap.dedent("""
    import sys, time, rclpy
    from rclpy.node import Node
    from hetform_msgs.msg import RelativePose
    rclpy.init()
    node = Node("remote_talker")
    pub = node.create_publisher(RelativePose, "/cross_process", 10)
    end = time.monotonic() + 20
    while pub.get_subscription_count() == 0 and time.monotonic() < end:
        time.sleep(0.01)
    for k in range(200):
        pub.publish(RelativePose(observer_id=4, target_id=2, dx=float(k)))
        time.sleep(0.02)
    node.destroy_node(); rclpy.shutdown()
""")


def test_two_processes_exchange_a_message(ros_context, executor, domain_id):
    listener = Node("listener", context=ros_context)
    got = []
    listener.create_subscription(RelativePose, "/cross_process", got.append, 10)
    executor.add_node(listener)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    proc = subprocess.Popen([sys.executable, "-c", PUBLISHER], env=env)
    try:
        assert wait_for(lambda: got, 20), "no message from the other process"
        assert (got[0].observer_id, got[0].target_id) == (4, 2)
    finally:
        proc.terminate()
        proc.wait(10)
