"""Unit (no master): control_msgs is wire-identical to upstream control_msgs 1.5 (kinetic/noetic):
every action, message and service of upstream is here, with upstream's md5sum."""
import pytest

import control_msgs.msg as msg
import control_msgs.srv as srv

# md5sums of upstream control_msgs 1.5.2 (ros-controls/control_msgs, tag 1.5.2, identical on
# kinetic-devel), computed with genmsg's own md5 logic (genmsg.gentools.compute_md5, the one
# genpy and gencpp use) from upstream's .msg/.srv files and the .msg files actionlib_msgs'
# genaction.py makes of its .action files, against Debian 12's std_msgs, geometry_msgs,
# actionlib_msgs and trajectory_msgs; FollowJointTrajectory{Goal,ActionGoal,Result,Action} agree
# with the getMD5() of upstream-generated rosserial headers.
UPSTREAM_MD5 = {
    "FollowJointTrajectoryAction": "bc4f9b743838566551c0390c65f1a248",
    "FollowJointTrajectoryActionFeedback": "d8920dc4eae9fc107e00999cce4be641",
    "FollowJointTrajectoryActionGoal": "cff5c1d533bf2f82dd0138d57f4304bb",
    "FollowJointTrajectoryActionResult": "c4fb3b000dc9da4fd99699380efcc5d9",
    "FollowJointTrajectoryFeedback": "10817c60c2486ef6b33e97dcd87f4474",
    "FollowJointTrajectoryGoal": "69636787b6ecbde4d61d711979bc7ecb",
    "FollowJointTrajectoryResult": "493383b18409bfb604b4e26c676401d2",
    "GripperCommand": "680acaff79486f017132a7f198d40f08",
    "GripperCommandAction": "950b2a6ebe831f5d4f4ceaba3d8be01e",
    "GripperCommandActionFeedback": "653dff30c045f5e6ff3feb3409f4558d",
    "GripperCommandActionGoal": "aa581f648a35ed681db2ec0bf7a82bea",
    "GripperCommandActionResult": "143702cb2df0f163c5283cedc5efc6b6",
    "GripperCommandFeedback": "e4cbff56d3562bcf113da5a5adeef91f",
    "GripperCommandGoal": "86fd82f4ddc48a4cb6856cfa69217e43",
    "GripperCommandResult": "e4cbff56d3562bcf113da5a5adeef91f",
    "JointControllerState": "987ad85e4756f3aef7f1e5e7fe0595d1",
    "JointJog": "1685da700c8c2e1254afc92a5fb89c96",
    "JointTolerance": "f544fe9c16cf04547e135dd6063ff5be",
    "JointTrajectoryAction": "a04ba3ee8f6a2d0985a6aeaf23d9d7ad",
    "JointTrajectoryActionFeedback": "aae20e09065c3809e8a8e87c4c8953fd",
    "JointTrajectoryActionGoal": "a99e83ef6185f9fdd7693efe99623a86",
    "JointTrajectoryActionResult": "1eb06eeff08fa7ea874431638cb52332",
    "JointTrajectoryControllerState": "10817c60c2486ef6b33e97dcd87f4474",
    "JointTrajectoryFeedback": "d41d8cd98f00b204e9800998ecf8427e",
    "JointTrajectoryGoal": "2a0eff76c870e8595636c2a562ca298e",
    "JointTrajectoryResult": "d41d8cd98f00b204e9800998ecf8427e",
    "PidState": "b138ec00e886c10e73f27e8712252ea6",
    "PointHeadAction": "7252920f1243de1b741f14f214125371",
    "PointHeadActionFeedback": "33c9244957176bbba97dd641119e8460",
    "PointHeadActionGoal": "b53a8323d0ba7b310ba17a2d3a82a6b8",
    "PointHeadActionResult": "1eb06eeff08fa7ea874431638cb52332",
    "PointHeadFeedback": "cce80d27fd763682da8805a73316cab4",
    "PointHeadGoal": "8b92b1cd5e06c8a94c917dc3209a4c1d",
    "PointHeadResult": "d41d8cd98f00b204e9800998ecf8427e",
    "SingleJointPositionAction": "c4a786b7d53e5d0983decf967a5a779e",
    "SingleJointPositionActionFeedback": "3503b7cf8972f90d245850a5d8796cfa",
    "SingleJointPositionActionGoal": "4b0d3d091471663e17749c1d0db90f61",
    "SingleJointPositionActionResult": "1eb06eeff08fa7ea874431638cb52332",
    "SingleJointPositionFeedback": "8cee65610a3d08e0a1bded82f146f1fd",
    "SingleJointPositionGoal": "fbaaa562a23a013fd5053e5f72cbb35c",
    "SingleJointPositionResult": "d41d8cd98f00b204e9800998ecf8427e",
}
UPSTREAM_SRV_MD5 = {
    "QueryCalibrationState": "28af3beedcb84986b8e470dc5470507d",
    "QueryTrajectoryState": "ec93cdecbd8062d761aa52b7c90cd44b",
}
ACTIONS = ("FollowJointTrajectory", "GripperCommand", "JointTrajectory", "PointHead", "SingleJointPosition")
PARTS = ("Action", "ActionGoal", "ActionResult", "ActionFeedback", "Goal", "Result", "Feedback")


def test_control_msgs_has_all_of_upstream():
    names = {a + p for a in ACTIONS for p in PARTS}
    names |= {"GripperCommand", "JointControllerState", "JointJog", "JointTolerance",
              "JointTrajectoryControllerState", "PidState"}
    assert names == set(UPSTREAM_MD5) and len(UPSTREAM_MD5) == 41
    generated = {n for n in dir(msg) if isinstance(getattr(msg, n), type) and hasattr(getattr(msg, n), "_md5sum")}
    assert generated == set(UPSTREAM_MD5)


@pytest.mark.parametrize("name", sorted(UPSTREAM_MD5))
def test_control_msgs_md5_matches_upstream(name):
    cls = getattr(msg, name)
    assert cls._type == "control_msgs/" + name
    assert cls._md5sum == UPSTREAM_MD5[name]


@pytest.mark.parametrize("name", sorted(UPSTREAM_SRV_MD5))
def test_control_srv_md5_matches_upstream(name):
    assert getattr(srv, name)._md5sum == UPSTREAM_SRV_MD5[name]


def test_follow_joint_trajectory_layout():
    """The fields a trajectory client fills and the error codes it reads."""
    g = msg.FollowJointTrajectoryGoal
    assert list(zip(g.__slots__, g._slot_types)) == [
        ("trajectory", "trajectory_msgs/JointTrajectory"), ("path_tolerance", "control_msgs/JointTolerance[]"),
        ("goal_tolerance", "control_msgs/JointTolerance[]"), ("goal_time_tolerance", "duration")]
    r = msg.FollowJointTrajectoryResult
    assert r.__slots__ == ["error_code", "error_string"]
    assert (r.SUCCESSFUL, r.INVALID_GOAL, r.INVALID_JOINTS, r.OLD_HEADER_TIMESTAMP, r.PATH_TOLERANCE_VIOLATED,
            r.GOAL_TOLERANCE_VIOLATED) == (0, -1, -2, -3, -4, -5)
    t = msg.JointTolerance
    assert list(zip(t.__slots__, t._slot_types)) == [("name", "string"), ("position", "float64"),
                                                      ("velocity", "float64"), ("acceleration", "float64")]
