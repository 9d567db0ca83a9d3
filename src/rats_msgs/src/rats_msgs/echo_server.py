"""A minimal RATS action server: the protocol's smoke test.

It serves ``rats_msgs/RatsAction`` at ``/<node>/rats`` with actionlib's ``ActionServer``,
validates each goal against the envelope schema and answers with the same header, the goal's
``params`` echoed, ``error_code`` 0 — or a non-zero code (INVALID_JSON, SCHEMA) and ABORTED.
The rats framework's members do the real work; this module only proves the ROS runtime.

    python -m rats_msgs.echo_server              # node "echo", serves /echo/rats
    python -m rats_msgs.echo_server --client '{"a": 1}'   # one round trip, prints the result
"""
import argparse
import json
import sys

import jsonschema

from rats_msgs import MAX_MESSAGE_BYTES, MAX_NESTING_DEPTH, envelope_schema, nesting_depth_exceeds
from rats_msgs.envelope import make_envelope
from rats_msgs.error_codes import ErrorCode

_VALIDATOR = jsonschema.Draft202012Validator(envelope_schema())


def answer(goal_json, agent_id="echo"):
    """Pure function: the result envelope (a dict) for a goal string."""
    if len(goal_json.encode("utf-8")) > MAX_MESSAGE_BYTES:
        return make_envelope(agent_id, "unknown", {}, error_code=ErrorCode.INVALID_JSON,
                             error_message="message larger than %d bytes" % MAX_MESSAGE_BYTES)
    if nesting_depth_exceeds(goal_json):
        return make_envelope(agent_id, "unknown", {}, error_code=ErrorCode.INVALID_JSON,
                             error_message="message nests deeper than %d levels" % MAX_NESTING_DEPTH)
    try:
        goal = json.loads(goal_json)
    except (ValueError, RecursionError) as e:
        return make_envelope(agent_id, "unknown", {}, error_code=ErrorCode.INVALID_JSON,
                             error_message="invalid JSON: %s" % e)
    errors = sorted(_VALIDATOR.iter_errors(goal), key=lambda e: list(e.path))
    if errors:
        return make_envelope(agent_id, "unknown", {}, error_code=ErrorCode.SCHEMA,
                             error_message="envelope: %s at /%s" % (errors[0].message,
                                                                    "/".join(map(str, errors[0].path))))
    h = goal["header"]
    return make_envelope(agent_id, h["action_id"], goal["params"], goal_id=h.get("goal_id", ""),
                         error_code=ErrorCode.OK, error_message="")


class EchoServer:
    """actionlib ActionServer around :func:`answer`; starts only once it is ready."""

    def __init__(self, name):
        import actionlib
        from rats_msgs.msg import RatsAction
        self.name = name
        self._server = actionlib.ActionServer("~rats", RatsAction, self._on_goal, auto_start=False)
        self._server.start()

    def _on_goal(self, handle):
        from rats_msgs.msg import RatsFeedback, RatsResult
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
    import actionlib
    import rospy
    from rats_msgs.msg import RatsAction, RatsGoal
    client = actionlib.SimpleActionClient(server_ns, RatsAction)
    if not client.wait_for_server(rospy.Duration(timeout)):
        raise RuntimeError("no RATS action server at %s within %.0f s" % (server_ns, timeout))
    goal = make_envelope(server_ns.strip("/").split("/")[0], "echo", params)
    client.send_goal_and_wait(RatsGoal(json=json.dumps(goal)), rospy.Duration(timeout))
    return client.get_state(), json.loads(client.get_result().json)


def main(argv=None):
    import rospy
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
