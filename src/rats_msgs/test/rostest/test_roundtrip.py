#!/usr/bin/env python3
"""rostest: a hand-written JSON goal through a stock actionlib.SimpleActionClient."""
import json
import time
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from rats_msgs.msg import RatsAction, RatsGoal, RatsFeedback


class RoundTrip(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_roundtrip")
        cls.client = actionlib.SimpleActionClient("/echo/rats", RatsAction)
        assert cls.client.wait_for_server(rospy.Duration(60)), "no /echo/rats server within 60 s"

    def send(self, text):
        feedback = []
        self.client.send_goal(RatsGoal(json=text), feedback_cb=feedback.append)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(30)), "no result within 30 s")
        return self.client.get_state(), json.loads(self.client.get_result().json), feedback

    def test_json_goal_round_trips(self):
        text = '{"header": {"protocol": 1, "agent_id": "echo", "action_id": "ping", "goal_id": "g1"},' \
               ' "params": {"object": "eraser", "size": [0.06, 0.018, 0.012]}}'
        state, result, feedback = self.send(text)
        self.assertEqual(state, GoalStatus.SUCCEEDED)
        self.assertEqual(result["header"]["error_code"], 0)
        self.assertEqual(result["header"]["action_id"], "ping")
        self.assertEqual(result["header"]["goal_id"], "g1")
        self.assertEqual(result["params"], {"object": "eraser", "size": [0.06, 0.018, 0.012]})
        # feedback and result travel on different topics: the feedback may land after the result
        deadline = time.monotonic() + 5.0
        while not feedback and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertTrue(feedback, "no feedback within 5 s of the result")
        self.assertIsInstance(feedback[0], RatsFeedback)
        self.assertEqual(json.loads(feedback[0].json)["params"]["progress"], 1.0)

    def test_malformed_json_is_aborted_with_code_and_server_lives(self):
        state, result, _ = self.send('{"header": ')
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertEqual(result["header"]["error_code"], 1)  # INVALID_JSON
        state, result, _ = self.send('{"header": {"protocol": 1}, "params": {}}')
        self.assertEqual(result["header"]["error_code"], 2)  # SCHEMA
        # still alive
        state, result, _ = self.send('{"header": {"protocol": 1, "agent_id": "echo", "action_id": "ping"}, "params": {}}')
        self.assertEqual(state, GoalStatus.SUCCEEDED)


if __name__ == "__main__":
    rostest.rosrun("rats_msgs", "test_roundtrip", RoundTrip)
