#!/usr/bin/env python3
"""rostest: what youbot_driver_ros_interface offers besides the brics topics, by plain ROS clients -
the arm_1/arm_controller/follow_joint_trajectory action (control_msgs/FollowJointTrajectory, an
actionlib client as upstream's youbot_ros_simple_trajectory and MoveIt use it), arm_1/calibrate,
and switchOnMotors failing with a joint on its limit."""
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal, FollowJointTrajectoryResult
from trajectory_msgs.msg import JointTrajectoryPoint

from lab_sim.testing import ARM_JOINTS, call_empty, connect_lab
from ros_helpers.processes import wait_until

# youbot_ros_simple_trajectory's points (Locomotec's example): at (p + 1) / 2 s, velocities and
# accelerations 0
SIMPLE = [[1.5, 0.2, -0.3, 0.3, 1.5], [2.0, 0.2, -0.3, 0.8, 1.5], [2.5, 0.2, -0.3, 0.6, 1.5], [1.5, 0.2, -0.3, 0.3, 1.5]]


def goal(points, times, names=ARM_JOINTS):
    g = FollowJointTrajectoryGoal()
    g.trajectory.joint_names = list(names)
    for q, t in zip(points, times):
        g.trajectory.points.append(JointTrajectoryPoint(positions=list(q), velocities=[0.0] * len(q),
                                                        accelerations=[0.0] * len(q),
                                                        time_from_start=rospy.Duration(t)))
    g.trajectory.header.stamp = rospy.Time.now()
    return g


class DriverExtras(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.clock, cls.c = connect_lab("test_lab_sim_driver_extras")
        cls.ac = {}
        for r in ("dummy", "rose"):
            cls.ac[r] = actionlib.SimpleActionClient("/%s/arm_1/arm_controller/follow_joint_trajectory" % r,
                                                     FollowJointTrajectoryAction)
            assert cls.ac[r].wait_for_server(rospy.Duration(30)), r

    def test_1_upstream_simple_trajectory_succeeds(self):
        """From the start pose (folded, where a youBot rests after start-up) the example's goal
        succeeds with error_code 0 about 2.5 s later (its last point at 2 s, one segment late)."""
        ac = self.ac["rose"]
        t0 = self.clock.now()
        ac.send_goal(goal(SIMPLE, [0.5, 1.0, 1.5, 2.0]))
        self.assertTrue(ac.wait_for_result(rospy.Duration(30)))
        took = self.clock.now() - t0
        self.assertEqual(ac.get_state(), GoalStatus.SUCCEEDED)
        self.assertEqual(ac.get_result().error_code, FollowJointTrajectoryResult.SUCCESSFUL)
        self.assertEqual(ac.get_goal_status_text(), "trajectory successful")
        self.assertGreater(took, 2.4)
        self.assertLess(took, 3.5)
        j = self.c["rose"].joints()
        for n, v in zip(ARM_JOINTS[1:], SIMPLE[-1][1:]):    # joints 2..5 are slow enough to follow
            self.assertAlmostEqual(j[n], v, delta=0.05)

    def test_2_malformed_goals_are_rejected(self):
        ac = self.ac["dummy"]
        for g in (goal(SIMPLE, [0.5] * 4, names=ARM_JOINTS[:4]),
                  goal([q[:4] for q in SIMPLE], [0.5, 1, 1.5, 2])):
            ac.send_goal(g)
            self.assertTrue(ac.wait_for_result(rospy.Duration(10)))
            self.assertEqual(ac.get_state(), GoalStatus.REJECTED)

    def test_3_cancel_stops_the_arm(self):
        c, ac = self.c["dummy"], self.ac["dummy"]
        q0 = [c.joints()[n] for n in ARM_JOINTS]
        far = [2.5, 1.0, -1.5, 1.5, 2.5]
        steps = 8                                   # evenly spaced: upstream's one-segment delay is 1 s
        ac.send_goal(goal([[a + (b - a) * k / steps for a, b in zip(q0, far)] for k in range(steps + 1)],
                          [float(k) for k in range(steps + 1)]))
        self.clock.sleep(3.0)
        ac.cancel_goal()
        self.assertTrue(ac.wait_for_result(rospy.Duration(10)))
        self.assertEqual(ac.get_state(), GoalStatus.PREEMPTED)
        self.clock.sleep(0.3)
        held = c.joints()
        self.clock.sleep(1.0)
        for n in ARM_JOINTS:
            self.assertAlmostEqual(c.joints()[n], held[n], delta=0.01)
        self.assertGreater(abs(held["arm_joint_1"] - q0[0]), 0.05)    # it had moved, and stopped short
        self.assertGreater(abs(held["arm_joint_1"] - far[0]), 0.5)

    def test_4_switch_on_with_a_joint_on_its_limit_fails(self):
        c = self.c["rose"]
        self.assertTrue(c.move_arm(dict(zip(ARM_JOINTS, [2.0, 1.2, -2.0, 1.8, 2.0])), timeout=20))
        call_empty("rose", "arm_1/switchOffMotors")
        # joint 2 falls onto its upper limit (2.618) and stays there
        self.assertTrue(wait_until(lambda: c.joints()["arm_joint_2"] > 2.6179, 20), c.joints())
        self.clock.sleep(1.0)
        with self.assertRaises(rospy.ServiceException) as err:
            call_empty("rose", "arm_1/switchOnMotors")
        self.assertIn("arm_joint_2", str(err.exception))
        lying = c.joints()
        self.clock.sleep(0.5)
        self.assertAlmostEqual(c.joints()["arm_joint_2"], lying["arm_joint_2"], delta=0.01)
        # a position command drives the joints again, as upstream
        self.assertTrue(c.move_arm(dict(zip(ARM_JOINTS, [2.0, 1.2, -2.0, 1.8, 2.0])), timeout=20))

    def test_5_calibrate_ends_on_the_calibration_stops(self):
        c = self.c["dummy"]
        self.assertTrue(c.move_arm(dict(zip(ARM_JOINTS, [1.0, 0.6, -0.6, 0.6, 1.0])), timeout=20))
        t0 = self.clock.now()
        call_empty("dummy", "arm_1/calibrate")            # returns when done (1 rpm: ~10 s sim)
        self.assertGreater(self.clock.now() - t0, 0.9 / (2 * 3.14159 / 60))
        j = c.joints()
        ends = {"arm_joint_1": 0.0100692, "arm_joint_2": 0.0100692, "arm_joint_3": -0.0157080,
                "arm_joint_4": 0.0221239, "arm_joint_5": 0.1106195}
        for n, v in ends.items():
            self.assertAlmostEqual(j[n], v, delta=0.03)


if __name__ == "__main__":
    rostest.rosrun("lab_sim", "lab_sim_driver_extras", DriverExtras)
