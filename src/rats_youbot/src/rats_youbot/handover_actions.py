"""The member side of the youBot handover (SPEC §8, §10; issue 10): the actions every
:class:`rats_youbot.member.ArmMember` offers for the core's ``handover`` step
(:mod:`rats_youbot.handover`). Poses are tool poses, 4x4 or [x, y, z, roll, pitch, yaw], in
``frame``, default ``map``:

| id | params | result |
|---|---|---|
| ``arm_base`` | ``{frame: "map"}`` | ``{pose: 4x4 of arm_link_0, frame, holding, mobile, object}`` (``object``: the memory path of what this arm picked and holds, else None); no motion |
| ``handover_prepare`` | ``{pose, frame, standoff: 0.04, open: false, dry_run: false}`` | moves to ``standoff`` m back along the pose's approach (z) axis — the linear stretch to the pose is planned first (UNREACHABLE, no motion, if any of it is out of reach); ``open`` opens the gripper first; ``{q, pose, target}``; ``dry_run``: no motion, ``pose`` = the planned pose at ``pose`` (which way the symmetric gripper turns) |
| ``handover_approach`` | ``{distance: 0.04, step: 0.005, frame}`` | linear along +z (the approach), ``{q, pose, ...}`` |
| ``handover_retreat`` | ``{distance: 0.04, step: 0.005, frame}`` | linear along −z, ``{q, pose, ...}`` |

``pose`` in the results: the reached tool pose (forward kinematics of the joint states) in ``frame``.
The defaults of ``standoff`` and ``step`` are the step's (:data:`rats_youbot.handover.HANDOVER_DEFAULTS`).
"""
import numpy as np

import rats_ik
from rats import Action, RatsError
from rats_msgs.error_codes import ErrorCode

from rats_youbot.arm_actions import POSE_SCHEMA, Approach, ArmAction, plan_to_pose, qlist
from rats_youbot.handover import HANDOVER_DEFAULTS


def _map_pose(member, T_local, frame):
    """A local (arm_link_0) tool pose in ``frame`` (list of lists, rounded)."""
    if frame in ("local", "", getattr(member.io, "local_frame", "arm_link_0")):
        T = T_local
    else:
        T = _lookup(member, frame) @ T_local
    return [[round(float(v), 9) for v in row] for row in T]


def _lookup(member, frame):
    """arm_link_0 in ``frame`` (4x4) or PRECONDITION."""
    local = getattr(member.io, "local_frame", "arm_link_0")
    try:
        return member.lookup(frame, local)
    except Exception as e:
        raise RatsError(ErrorCode.PRECONDITION, "%s: cannot transform %s into %s: %s" % (member.id, local, frame, e))


class ArmBase(Action):
    id = "arm_base"
    description = ("pose of this arm's base (arm_link_0) in a frame (default map), whether it holds something (and "
                   "what it picked), whether it drives")
    schema = {"type": "object", "additionalProperties": False,
              "properties": {"frame": {"type": "string", "default": "map"}}}

    def cost(self, ctx):
        return 0.05

    def execute(self, ctx):
        m = self.member
        frame = ctx.params.get("frame", "map")
        T = _lookup(m, frame)
        q = m.current_q()
        return {"pose": [[round(float(v), 6) for v in row] for row in T], "frame": frame,
                "holding": bool(m.holding), "mobile": "move_base" in m.actions,
                "object": getattr(m, "held_object", None) if m.holding else None,
                "q": None if q is None else qlist(q)}


class HandoverPrepare(ArmAction):
    id = "handover_prepare"
    description = ("to the handover pose's stand-off (m back along its approach axis; the linear stretch is "
                   "planned first), optionally opening the gripper first")
    schema = {"type": "object", "required": ["pose"], "additionalProperties": False,
              "properties": {"pose": POSE_SCHEMA, "frame": {"type": "string", "default": "map"},
                             "standoff": {"type": "number", "minimum": 0.0, "maximum": 0.2},
                             "step": {"type": "number", "minimum": 0.001, "maximum": 0.05},
                             "open": {"type": "boolean", "default": False},
                             "dry_run": {"type": "boolean", "default": False}}}

    def plan(self, ctx, q_now):
        """(q at the stand-off, the stand-off pose (local), q at the pose); read-only."""
        p, _, poses = plan_to_pose(self.member, self.id, ctx, "map", q_now,
                                   standoff=float(ctx.params.get("standoff", HANDOVER_DEFAULTS["standoff"])),
                                   step=float(ctx.params.get("step", HANDOVER_DEFAULTS["step"])),
                                   symmetric_gripper=True)
        return p.q[0], poses[0], p.q[-1]

    def target(self, ctx, q_now):
        return self.plan(ctx, q_now)[0]

    def execute(self, ctx):
        m = self.member
        frame = ctx.params.get("frame", "map")
        if ctx.params.get("dry_run"):    # the plan only: the pose the arm would take at the handover pose
            q, pre, q_end = self.plan(ctx, m.require_q())
            return {"q": qlist(q_end), "q_standoff": qlist(q), "pose": _map_pose(m, rats_ik.fk(q_end), frame),
                    "target": _map_pose(m, pre, frame), "dry_run": True}
        if ctx.params.get("open"):
            m.run_local("gripper_open", {}, ctx)
        with m.arm_locked(ctx):
            q_now = m.require_q()
            q, pre, _ = self.plan(ctx, q_now)
            res = m.move_arm(q, ctx, what="handover stand-off")
            out = self.result(res)
            out.update({"pose": _map_pose(m, rats_ik.fk(res.q), frame), "target": _map_pose(m, pre, frame)})
            return out


class _Linear(Approach):
    sign = 1.0
    schema = {"type": "object", "additionalProperties": False,
              "properties": {"distance": {"type": "number", "minimum": 0.0, "maximum": 0.2},
                             "step": {"type": "number", "minimum": 0.001, "maximum": 0.05},
                             "frame": {"type": "string", "default": "map"}}}

    def waypoints(self, ctx, q_now):
        p = dict(ctx.params)
        p["distance"] = self.sign * float(p.get("distance", HANDOVER_DEFAULTS["standoff"]))
        p.pop("frame", None)
        return super().waypoints(ctx.child(params=p), q_now)

    def execute(self, ctx):
        out = super().execute(ctx)
        frame = ctx.params.get("frame", "map")
        m = self.member
        out["pose"] = _map_pose(m, rats_ik.pose(*out["pose"]), frame)
        out["target"] = _map_pose(m, rats_ik.pose(*out["target"]), frame)
        return out


class HandoverApproach(_Linear):
    id = "handover_approach"
    description = "linear approach along the gripper z axis (default the 0.04 m stand-off, 5 mm steps)"
    sign = 1.0


class HandoverRetreat(_Linear):
    id = "handover_retreat"
    description = "linear retreat against the gripper z axis (default 0.04 m, 5 mm steps)"
    sign = -1.0


ACTION_CLASSES = (ArmBase, HandoverPrepare, HandoverApproach, HandoverRetreat)

