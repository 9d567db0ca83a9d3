"""The ROS side of rats_msgs (rospy, actionlib): the echo action server and a one-goal client.

It serves ``rats_msgs/RatsAction`` at ``/<node>/rats`` with actionlib's ``ActionServer`` and
answers each goal with :func:`rats_msgs.echo_server.answer` (ROS-free): the goal's ``params``
echoed and ``error_code`` 0, or INVALID_JSON / SCHEMA and ABORTED. The rats framework's members
do the real work; this only proves the ROS runtime.

    rosrun rats_msgs echo_server                       # node "echo", serves /echo/rats
    rosrun rats_msgs echo_server --client '{"a": 1}'   # one round trip, prints the result
"""
import argparse
import json
import sys

import actionlib
import rospy
from rats_msgs.msg import RatsAction, RatsFeedback, RatsGoal, RatsResult

from rats_msgs.echo_server import answer
from rats_msgs.envelope import make_envelope
from rats_msgs.error_codes import ErrorCode


class EchoServer:
    """actionlib ActionServer around :func:`answer`; starts only once it is ready."""

    def __init__(self, name):
        self.name = name
        self._server = actionlib.ActionServer("~rats", RatsAction, self._on_goal, auto_start=False)
        self._server.start()

    def _on_goal(self, handle):
        handle.set_accepted()
        result = answer(handle.get_goal().json, self.name)
        handle.publish_feedback(RatsFeedback(json=json.dumps({"header": result["header"],
                                                              "params": {"progress": 1.0}})))
        msg = RatsResult(json=json.dumps(result))
        if result["header"]["error_code"] == ErrorCode.OK:
            handle.set_succeeded(msg)
        else:
            handle.set_aborted(msg, result["header"]["error_message"])


def round_trip(server_ns, params, timeout=10.0):
    """Send one goal with a stock SimpleActionClient; returns (actionlib state, result dict)."""
    client = actionlib.SimpleActionClient(server_ns, RatsAction)
    if not client.wait_for_server(rospy.Duration(timeout)):
        raise RuntimeError("no RATS action server at %s within %.0f s" % (server_ns, timeout))
    goal = make_envelope(server_ns.strip("/").split("/")[0], "echo", params)
    client.send_goal_and_wait(RatsGoal(json=json.dumps(goal)), rospy.Duration(timeout))
    return client.get_state(), json.loads(client.get_result().json)


def main(argv=None):
    parser = argparse.ArgumentParser(description="RATS echo action server (protocol smoke test)")
    parser.add_argument("--client", metavar="PARAMS_JSON", help="send one goal to /echo/rats and print the result")
    args = parser.parse_args(rospy.myargv(argv if argv is not None else sys.argv)[1:])
    if args.client is not None:
        rospy.init_node("echo_client", anonymous=True)
        state, result = round_trip("/echo/rats", json.loads(args.client))
        print("[echo] round trip: state %d, result %s" % (state, json.dumps(result)))
        return 0 if result["header"]["error_code"] == 0 else 1
    rospy.init_node("echo")
    EchoServer("echo")
    rospy.loginfo("echo: serving %s", rospy.resolve_name("~rats"))
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
