"""Toy members for tests, the bench and demos: ``echo``, ``add``, ``sleep``, ``fail``, ``count``.

    rosrun rats toy_member __name:=alpha _cost_scale:=2.0

The node (``nodes/toy_member``) passes ``ros_helpers.ros_io.load_params`` as ``load``: ``~cost_scale`` (config/toy_member.yaml) is
read in :meth:`ToyMember.on_start`, after ``init_node``.
"""
import time

from rats_msgs.error_codes import ErrorCode
from ros_helpers import params

from rats.action import Action
from rats.errors import RatsError
from rats.member import Member


class Echo(Action):
    id = "echo"
    description = "return the params unchanged"
    schema = {"type": "object"}

    def cost(self, ctx):
        return 0.001

    def execute(self, ctx):
        return dict(ctx.params)


class Add(Action):
    id = "add"
    description = "sum = a + b; writes it to memory at `store` if given"
    schema = {"type": "object", "required": ["a", "b"],
              "properties": {"a": {"type": "number"}, "b": {"type": "number"},
                             "store": {"type": "string"}}}

    def cost(self, ctx):
        return self.member.cost_scale * 1.0

    def execute(self, ctx):
        s = ctx.params["a"] + ctx.params["b"]
        if "store" in ctx.params:
            ctx.memory.set(ctx.params["store"], s)
        return {"sum": s}


class Sleep(Action):
    id = "sleep"
    description = "sleep `seconds` (wall), with feedback; cancelable"
    schema = {"type": "object", "properties": {"seconds": {"type": "number", "minimum": 0, "maximum": 600}}}

    def cost(self, ctx):
        return self.member.cost_scale * float(ctx.params.get("seconds", 1.0))

    def execute(self, ctx):
        total = float(ctx.params.get("seconds", 1.0))
        t0 = time.monotonic()
        while time.monotonic() - t0 < total:
            if ctx.cancel_requested():
                raise RatsError(ErrorCode.ABORTED_BY_CORE, "sleep canceled")
            ctx.feedback((time.monotonic() - t0) / total if total else 1.0, "sleeping")
            time.sleep(min(0.05, total))
        self.member.sleeps += 1
        return {"slept": total, "member": self.member.id}


class Fail(Action):
    id = "fail"
    description = "fail with `code` (default PRECONDITION)"
    schema = {"type": "object", "properties": {"code": {"type": "integer", "minimum": 1}}}

    def execute(self, ctx):
        raise RatsError(ctx.params.get("code", ErrorCode.PRECONDITION), "failing on purpose")


class Count(Action):
    id = "count"
    description = "how often safe_state() and sleep ran"
    schema = {"type": "object"}

    def execute(self, ctx):
        return {"safe_calls": self.member.safe_calls, "sleeps": self.member.sleeps}


TOY_DEFAULTS = params.declared("rats", "toy_member")   # config/toy_member.yaml


class ToyMember(Member):
    """``load(defaults)``: the node's parameter loader (``ros_helpers.ros_io.load_params``; None:
    keep ``cost_scale``), called with :data:`TOY_DEFAULTS` on start."""

    def __init__(self, member_id="toy", cost_scale=1.0, load=None):
        self.cost_scale = cost_scale
        self._load = load
        self.safe_calls = 0
        self.sleeps = 0
        super().__init__(member_id, actions=[Echo(self), Add(self), Sleep(self), Fail(self), Count(self)])

    def on_start(self):
        if self._load is not None:
            self.cost_scale = self._load(TOY_DEFAULTS)["cost_scale"]   # bids scale with it

    def safe_state(self):
        self.safe_calls += 1
