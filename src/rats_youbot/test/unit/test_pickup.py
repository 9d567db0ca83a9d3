"""pickup / place (rats_youbot.pickup) on a fake arm with a fake Eye and a fake base (no ROS)."""
import math

import numpy as np
import pytest

import rats_ik
from rats import RatsError
from rats.testing import FakeContext
from rats_msgs.error_codes import ErrorCode
from rats_youbot.member import ArmMember
from rats_youbot.testing import FakeArm, FakeClock

SIZE = [0.06, 0.018, 0.012]
PLATE = 0.15                         # Rose's arm frame is 0.15 m above the floor


def yaw_pose(x, y, z, yaw):
    return rats_ik.pose(x, y, z, 0.0, 0.0, yaw)


class FakeRoseLab:
    """Rose's arm frame in map (yaw pi: facing the east wall), an object on the floor, an Eye that
    sees it within ~0.6 m of the arm, a base that moves the arm frame by move_base."""

    def __init__(self, obj=(1.2, 1.2, 0.3), visible=True):
        self.arm_xy = np.array([1.457, 1.2])
        self.obj = obj
        self.visible = visible
        self.calls = []

    def T_map_local(self):
        return yaw_pose(self.arm_xy[0], self.arm_xy[1], PLATE, math.pi)

    def install(self, m, arm):
        m.io = arm.io().follow("rose/arm_link_0", self.T_map_local)

    def eye(self, params):
        self.calls.append("find_obj_near")
        top = yaw_pose(self.obj[0], self.obj[1], SIZE[2], self.obj[2])
        local = np.linalg.inv(self.T_map_local()) @ top
        if not self.visible or np.hypot(*local[:2, 3]) > 0.6:
            raise RatsError(ErrorCode.PRECONDITION, "eye: no object in view")
        yaw = math.atan2(local[1, 0], local[0, 0])
        return {"position": {"frame": "rose/arm_link_0", "xyz": local[:3, 3].tolist(), "yaw": yaw, "source": "eye"}}

    def loc(self, params):
        return {"x": float(self.arm_xy[0] + 0.143), "y": float(self.arm_xy[1]), "yaw": math.pi}

    def move_base(self, params):
        self.calls.append(("move_base", round(params["x"], 3), round(params["y"], 3)))
        self.move_params = dict(params)
        self.arm_xy = np.array([params["x"] - 0.143, params["y"]])
        return {"x": params["x"], "y": params["y"], "yaw": math.pi, "moves": 1}

    def answers(self):
        return {("eye", "find_obj_near"): self.eye, ("rose", "loc"): self.loc, ("rose", "move_base"): self.move_base}


def rose(lab, width=0.018, pipeline="ours"):
    clock = FakeClock()
    arm = FakeArm(clock, q=rats_ik.FOLD)
    arm.object_width = width
    m = ArmMember("rose", io=arm.io(), config={"require_light": False, "eye_id": "eye", "surface_frame": "map",
                                               "pipeline": pipeline})
    m.mobile = True
    lab.install(m, arm)
    return m, arm


def memory(position=None):
    mem = {"objects/eraser/size": SIZE}
    if position is not None:
        mem["objects/eraser/position"] = position
    return mem


def run(m, action, params, mem, lab):
    ctx = FakeContext(params, memory=mem, calls=lab.answers(), member=m)
    return m.actions[action].execute(ctx), ctx


def in_candle(arm):
    return np.abs(arm.q - rats_ik.CANDLE).max() < 0.01


def test_pickup_in_reach_grasps_from_above_and_lifts():
    lab = FakeRoseLab(obj=(1.2, 1.2, 0.3))
    m, arm = rose(lab)
    res, ctx = run(m, "pickup", {"object": "objects/eraser"}, memory(), lab)
    assert res["attempts"] == 1 and res["held_by"] == "rose"
    assert ctx.memory.get("objects/eraser/held_by") == "rose" and m.holding and in_candle(arm)
    g = rats_ik.pose(*res["grasp"])
    assert np.dot(g[:3, 2], [0, 0, 1]) < -0.999                     # straight down
    local_obj_axis = np.linalg.inv(lab.T_map_local())[:3, :3] @ [math.cos(0.3), math.sin(0.3), 0]
    assert abs(np.dot(g[:3, 1], local_obj_axis)) < 1e-6                # fingers across the long axis
    assert g[2, 3] == pytest.approx(-PLATE + SIZE[2] * 0.25, abs=1e-6)   # 9 of 12 mm between the fingers (grasp_depth 0.75)
    assert arm.gripper_commands and lab.calls == ["find_obj_near"]
    assert "pickup" in m.task_ids and "place" in m.task_ids


def test_out_of_reach_drives_the_correction_and_measures_again():
    lab = FakeRoseLab(obj=(0.95, 1.3, 0.0))                           # 0.5 m ahead of the arm
    m, arm = rose(lab)
    m.base_accept = 0.1     # Rose's ~drive_accept (RoseMember.base_accept): the next attempt measures again
    res, ctx = run(m, "pickup", {"object": "objects/eraser"}, memory(), lab)
    assert res["attempts"] == 2 and lab.move_params["accept"] == pytest.approx(0.1)
    assert lab.calls[0] == "find_obj_near" and lab.calls[1][0] == "move_base" and lab.calls[2] == "find_obj_near"
    local = np.linalg.inv(lab.T_map_local()) @ yaw_pose(0.95, 1.3, 0, 0)
    assert local[:2, 3] == pytest.approx([0.25, 0.0], abs=1e-6)      # the object came to the pickup spot


def test_object_not_where_memory_says_fails_after_ten_attempts_in_candle():
    lab = FakeRoseLab(obj=(3.5, 3.0, 0.0), visible=False)
    m, arm = rose(lab)
    mem = memory({"frame": "map", "xyz": [1.2, 1.2, 0.006], "yaw": 0.0, "source": "hawk"})
    with pytest.raises(RatsError) as e:
        run(m, "pickup", {"object": "objects/eraser"}, mem, lab)
    assert e.value.code == ErrorCode.PICKUP_FAILED and e.value.params["attempts"] == 10
    assert lab.calls.count("find_obj_near") == 10 and in_candle(arm) and not m.holding
    moves = [c for c in lab.calls if c[0] == "move_base"]
    assert len(moves) <= 1                                               # one correction, then nothing to correct


def test_an_eye_that_died_ends_the_pickup_member_lost_not_a_miss_to_retry():
    lab = FakeRoseLab(obj=(1.2, 1.2, 0.3))
    m, arm = rose(lab)

    def dead_eye(params):
        lab.calls.append("find_obj_near")
        raise RatsError(ErrorCode.MEMBER_LOST, "/eye/rats: the node /eye is gone while the goal ran",
                        {"lost_member": "eye"})
    lab.eye = dead_eye
    with pytest.raises(RatsError) as e:
        run(m, "pickup", {"object": "objects/eraser"}, memory({"frame": "map", "xyz": [1.2, 1.2, 0.006],
                                                               "yaw": 0.0, "source": "hawk"}), lab)
    assert e.value.code == ErrorCode.MEMBER_LOST and e.value.params["lost_member"] == "eye"
    assert lab.calls == ["find_obj_near"] and not arm.gripper_commands


def test_a_grasp_on_nothing_counts_as_an_attempt():
    lab = FakeRoseLab(obj=(1.2, 1.2, 0.3))
    m, arm = rose(lab, width=None)                                       # the fingers close to 0: nothing held
    with pytest.raises(RatsError) as e:
        run(m, "pickup", {"object": "objects/eraser"}, memory(), lab)
    assert e.value.code == ErrorCode.PICKUP_FAILED and in_candle(arm)


def test_thesis_pickup_gives_up_after_ten_corrections():
    """Thesis 7: failure 1 = the "Versuchsschranke, zehn Versuche" exceeded (table 4: k > 10). A
    base whose corrections never bring the object into reach: 10 corrections between 11 Eye
    measurements, then PICKUP_FAILED in candle."""
    lab = FakeRoseLab(obj=(0.95, 1.3, 0.0))                           # seen, 0.5 m ahead: out of reach
    lab.move_base = lambda params: lab.calls.append(("move_base",)) or {"x": 0.0, "y": 0.0}   # goes nowhere
    m, arm = rose(lab, pipeline="thesis")
    with pytest.raises(RatsError) as e:
        run(m, "pickup", {"object": "objects/eraser"}, memory(), lab)
    assert e.value.code == ErrorCode.PICKUP_FAILED and e.value.params["corrections"] == 10
    assert lab.calls.count("find_obj_near") == 11 and lab.calls.count(("move_base",)) == 10
    assert in_candle(arm) and "10 correction(s)" in e.value.message


def test_thesis_pickup_trusts_each_measurement_and_a_missed_grasp_fails_at_once():
    """Thesis 6.4.1: measure, correct while out of reach, grasp - no confirming second measurement
    (ours); 7: a "Fehlgriff" is failure 1 at once."""
    lab = FakeRoseLab(obj=(0.95, 1.3, 0.0))
    m, arm = rose(lab, pipeline="thesis")
    res, ctx = run(m, "pickup", {"object": "objects/eraser"}, memory(), lab)
    assert res["attempts"] == 2 and res["corrections"] == 1
    lab = FakeRoseLab(obj=(1.2, 1.2, 0.3))
    m, arm = rose(lab, width=None, pipeline="thesis")                   # closes on nothing
    with pytest.raises(RatsError) as e:
        run(m, "pickup", {"object": "objects/eraser"}, memory(), lab)
    assert e.value.code == ErrorCode.PICKUP_FAILED and e.value.params["attempts"] == 1 and in_candle(arm)
    assert "closed on nothing" in e.value.message


def test_pickup_refuses_bad_inputs_without_motion():
    lab = FakeRoseLab()
    m, arm = rose(lab)
    for mem, code in (({}, ErrorCode.MISSING_PARAM), ({"objects/eraser/size": [0.06, 0]}, ErrorCode.MISSING_PARAM)):
        with pytest.raises(RatsError) as e:
            run(m, "pickup", {"object": "objects/eraser"}, mem, lab)
        assert e.value.code == code
    with pytest.raises(RatsError) as e:
        m.actions["pickup"].validate({"object": "../etc"})
    assert e.value.code == ErrorCode.SCHEMA
    assert arm.arm_commands == [] and arm.gripper_commands == []


def test_place_puts_it_on_the_floor_at_the_target_and_updates_memory():
    lab = FakeRoseLab(obj=(1.2, 1.2, 0.3))
    m, arm = rose(lab)
    mem = memory()
    _, ctx = run(m, "pickup", {"object": "objects/eraser"}, mem, lab)
    res, ctx2 = run(m, "place", {"x": 1.25, "y": 1.1, "yaw": 0.5}, ctx.memory, lab)
    assert not m.holding and in_candle(arm)
    assert res["frame"] == "map" and res["xyz"] == pytest.approx([1.25, 1.1, SIZE[2] / 2], abs=1e-6)
    pos = ctx2.memory.get("objects/eraser/position")
    assert pos["xyz"] == pytest.approx([1.25, 1.1, SIZE[2] / 2], abs=1e-6) and pos["source"] == "rose"
    assert ctx2.memory.get("objects/eraser/held_by", None) is None
    with pytest.raises(RatsError) as e:                                  # nothing held any more
        run(m, "place", {"x": 1.25, "y": 1.1}, ctx2.memory, lab)
    assert e.value.code == ErrorCode.PRECONDITION


def test_dummy_picks_from_memory_on_its_table_and_fails_at_once_out_of_reach():
    clock = FakeClock()
    arm = FakeArm(clock, q=rats_ik.FOLD)
    arm.object_width = 0.018
    m = ArmMember("dummy", io=arm.io(), config={"require_light": False})
    T = yaw_pose(2.0, 3.45, 0.40, -math.pi / 2)
    m.io.transforms[("arm_link_0", "map")] = np.linalg.inv(T)
    m.io.transforms[("map", "arm_link_0")] = T
    mem = memory({"frame": "map", "xyz": [2.05, 3.2, 0.40 + SIZE[2] / 2], "yaw": 0.0, "source": "rose"})
    ctx = FakeContext({"object": "objects/eraser"}, memory=mem, member=m)
    assert m.actions["pickup"].execute(ctx)["attempts"] == 1 and m.holding
    res = m.actions["place"].execute(FakeContext({"x": 1.9, "y": 3.25, "yaw": 0.2}, memory=ctx.memory, member=m))
    assert res["xyz"] == pytest.approx([1.9, 3.25, 0.40 + SIZE[2] / 2], abs=1e-6) and not m.holding
    far = memory({"frame": "map", "xyz": [2.0, 2.5, 0.406], "yaw": 0.0, "source": "hawk"})
    with pytest.raises(RatsError) as e:
        m.actions["pickup"].execute(FakeContext({"object": "objects/eraser"}, memory=far, member=m))
    assert e.value.code == ErrorCode.PICKUP_FAILED and e.value.params["attempts"] == 1 and in_candle(arm)
