#!/usr/bin/env python3
"""rostest: a hand-written JSON goal through a stock actionlib.SimpleActionClient."""
import json
import time
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from rats_msgs.msg import RatsAction, RatsActionFeedback, RatsGoal


class RoundTrip(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_roundtrip")
        cls.client = actionlib.SimpleActionClient("/echo/rats", RatsAction)
        assert cls.client.wait_for_server(rospy.Duration(60)), "no /echo/rats server within 60 s"
        # Feedback is watched on the raw topic: SimpleActionClient drops feedback that lands after
        # the result (another topic, another thread), and the echo server sends both at once.
        cls.feedback = []
        cls.feedback_sub = rospy.Subscriber("/echo/rats/feedback", RatsActionFeedback,
                                            lambda m: cls.feedback.append(json.loads(m.feedback.json)))
        # rospy's publisher adds a link a moment after the handshake the client sees, and drops what
        # it publishes before that: warm up until a goal's feedback came through (≤ 30 s)
        deadline = time.monotonic() + 30.0
        while not cls.feedback_for("warm", 0.5):
            if time.monotonic() > deadline:
                raise AssertionError("no feedback on /echo/rats/feedback within 30 s of warm-up goals")
            cls.client.send_goal_and_wait(RatsGoal(json='{"header": {"protocol": 1, "agent_id": "echo",'
                                                        ' "action_id": "x", "goal_id": "warm"}, "params": {}}'),
                                          rospy.Duration(5))

    @classmethod
    def feedback_for(cls, goal_id, timeout):
        """The echo's feedback envelopes for ``goal_id`` seen within ``timeout`` s (may be [])."""
        deadline = time.monotonic() + timeout
        while True:
            got = [f for f in list(cls.feedback) if f["header"].get("goal_id") == goal_id]
            if got or time.monotonic() > deadline:
                return got
            time.sleep(0.02)

    def send(self, text):
        self.client.send_goal(RatsGoal(json=text))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(30)), "no result within 30 s")
        return self.client.get_state(), json.loads(self.client.get_result().json)

    def test_json_goal_round_trips(self):
        text = '{"header": {"protocol": 1, "agent_id": "echo", "action_id": "ping", "goal_id": "g1"},' \
               ' "params": {"object": "eraser", "size": [0.06, 0.018, 0.012]}}'
        state, result = self.send(text)
        self.assertEqual(state, GoalStatus.SUCCEEDED)
        self.assertEqual(result["header"]["error_code"], 0)
        self.assertEqual(result["header"]["action_id"], "ping")
        self.assertEqual(result["header"]["goal_id"], "g1")
        self.assertEqual(result["params"], {"object": "eraser", "size": [0.06, 0.018, 0.012]})
        # feedback and result travel on different topics: the feedback may land after the result
        feedback = self.feedback_for("g1", 5.0)
        self.assertTrue(feedback, "no feedback for goal g1 within 5 s of the result")
        self.assertEqual(feedback[0]["params"]["progress"], 1.0)

    def test_malformed_json_is_aborted_with_code_and_server_lives(self):
        state, result = self.send('{"header": ')
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertEqual(result["header"]["error_code"], 1)  # INVALID_JSON
        state, result = self.send('{"header": {"protocol": 1}, "params": {}}')
        self.assertEqual(result["header"]["error_code"], 2)  # SCHEMA
        # still alive
        state, result = self.send('{"header": {"protocol": 1, "agent_id": "echo", "action_id": "ping"}, "params": {}}')
        self.assertEqual(state, GoalStatus.SUCCEEDED)


if __name__ == "__main__":
    rostest.rosrun("rats_msgs", "test_roundtrip", RoundTrip)
