"""The signal light (thesis 5.3, SPEC §4, §10) without ROS: a state machine on an injected clock
that judges motion itself from the robots' driver readings.

States (``/signal_light/state``): ``green`` = every robot still, ``yellow`` = the 5 s blink that
announces a motion episode (nothing moves), ``red`` = an episode is running (something moves,
or a motion was announced and the robots have not yet been still for ``still_time``).

* ``warn(robot, what, urgent=False)`` — called by a member before every motion (arm, gripper,
  base); ``urgent`` (a safe state): red at once, no blink. Otherwise green:
  start one blink of ``blink_time`` (motion time: sim time in the lab) and return when it ends;
  yellow: join the running blink (one blink per episode, not per command); red: return at once.
  Every answered warn holds red for another ``still_time``, so a motion that starts a moment
  after its warn cannot meet a green light.
* ``sample(source, t, values)`` — a driver reading (joint positions, finger positions, base
  pose); a source whose values change faster than its threshold (per second) moves. Motion
  turns the light red at once — also an unannounced one (logged as a warning); red turns green
  once nothing moved for ``still_time``.
* ``tick()`` — recompute the state and publish a change; the node calls it periodically.

Every wait on the motion clock also has a wall bound (``wall_timeout``) and stops when the clock
does not advance for ``clock_stall`` wall seconds (a dead simulator) — TIMEOUT / HARDWARE.

    light = SignalLight(clock, publish=lambda s: pub.publish(String(s)))
    light.sample("rose/arm", t, q)           # from the joint_states callbacks
    light.warn("rose", "arm", cancel)        # blocks, then {"state", "waited", "blinked"}

:class:`SignalLightMember` offers it as the RATS member ``signal_light`` (actions ``warn`` and
``state``); its ROS I/O is :class:`rats_youbot.ros_io.light.RosLightIO`.
"""
import math
import threading

from rats import Action, Member, RatsError
from rats_msgs.error_codes import ErrorCode
from ros_helpers import params

GREEN, YELLOW, RED = "green", "yellow", "red"
STATES = (GREEN, YELLOW, RED)
MOTIONS = ("arm", "gripper", "base")

# config/signal_light.yaml: every ~param of the light, its unit (without the driver topics it watches)
LIGHT_DEFAULTS = {k: v for k, v in params.declared("rats_youbot", "signal_light").items() if not k.endswith("_topics")}


class MotionDetector:
    """Per source: moving when some value changed faster than ``threshold`` per second
    between two readings (motion time). A reading with the same or an older stamp is kept as
    the new reference (a reset simulator) but judges nothing."""

    def __init__(self, threshold):
        self.threshold = float(threshold)
        self._prev = None

    def update(self, t, values):
        values = [float(v) for v in values]
        prev, self._prev = self._prev, (float(t), values)
        if prev is None or len(prev[1]) != len(values):
            return False
        dt = float(t) - prev[0]
        if dt <= 1e-9:
            return False
        change = max((abs(a - b) for a, b in zip(values, prev[1])), default=0.0)
        return change / dt > self.threshold


class SignalLight:
    """The light's state machine. ``clock``: ``now()`` motion time, ``wall()``, ``sleep(s)``;
    ``publish(state)`` is called at every change (and once at start); ``log``: info/warn."""

    def __init__(self, clock, publish=None, config=None, log=None):
        self.clock = clock
        self.config = dict(LIGHT_DEFAULTS, **(config or {}))
        unknown = set(self.config) - set(LIGHT_DEFAULTS)
        if unknown:
            raise ValueError("signal light: unknown config keys %s" % sorted(unknown))
        for k, v in self.config.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError("signal light: %s must be a number >= 0, got %r" % (k, v))
        self._publish = publish
        self._log = log
        self._lock = threading.RLock()
        self._detectors = {}
        now = clock.now()
        # start red: whether the robots move is unknown until they were seen still for still_time;
        # a warn in that start-up red still blinks — nobody has been warned of anything yet (the
        # lamp shows red instead of yellow if something keeps moving during that blink)
        self._startup = True
        self._episode = True
        self._quiet_since = now
        self._last_motion = -math.inf
        self._blink_start = None
        self._blink_end = None
        self._last_now = now
        self.episodes = 0          # blinks started (one per motion episode)
        self.unannounced = 0       # motions seen while green or during the blink
        self._state = None
        self.tick()

    # -- inputs ---------------------------------------------------------------------------------
    def threshold_for(self, kind):
        return self.config[{"arm": "joint_speed", "gripper": "finger_speed", "base": "base_speed"}[kind]]

    def sample(self, source, t, values, kind="arm"):
        """One driver reading of ``source`` (e.g. "rose/arm") at motion time ``t``; ``kind``
        (arm | gripper | base) picks the threshold. Returns True when it shows motion."""
        with self._lock:
            det = self._detectors.get(source)
            if det is None:
                det = self._detectors[source] = MotionDetector(self.threshold_for(kind))
            moving = det.update(t, values)
            if moving:
                self.motion(source)
            return moving

    def motion(self, source=""):
        """Something moves now: red at once."""
        with self._lock:
            before = self._compute(self.clock.now())
            now = self.clock.now()
            self._last_motion = now
            if before == GREEN:
                self._episode = True
                self._quiet_since = now
                self.unannounced += 1
                self._warn("signal light: %s moves without an announcement (no warn before it)" % (source or "a robot"))
            elif before == YELLOW:
                self.unannounced += 1
                self._warn("signal light: %s moves during the yellow blink" % (source or "a robot"))
            self.tick()

    # -- state ----------------------------------------------------------------------------------
    def _compute(self, now):
        c = self.config
        if now < self._last_now - 1e-9:    # the clock went backwards (simulator reset): restart quiet time
            self._quiet_since = now
            self._last_motion = -math.inf
            if self._blink_end is not None:
                self._blink_start, self._blink_end = now, now + c["blink_time"]
        self._last_now = now
        if self._blink_end is not None:
            if now < self._blink_end - 1e-9:
                return RED if self._last_motion >= self._blink_start else YELLOW
            self._episode = True
            self._quiet_since = max(self._quiet_since, self._blink_end)
            self._blink_start = self._blink_end = None
        if self._episode:
            if now - max(self._last_motion, self._quiet_since) >= c["still_time"] - 1e-9:
                self._episode = self._startup = False
                return GREEN
            return RED
        return GREEN

    @property
    def state(self):
        with self._lock:
            return self._compute(self.clock.now())

    def tick(self):
        """Recompute; publish when the state changed. Returns the state."""
        with self._lock:
            s = self._compute(self.clock.now())
            changed = s != self._state
            self._state = s
        if changed:
            self._info("signal light: %s" % s)
            if self._publish is not None:
                self._publish(s)
        return s

    def blink_remaining(self):
        """Read-only: motion time until a warn now would return (s)."""
        with self._lock:
            now = self.clock.now()
            s = self._compute(now)
            if s == GREEN or self._startup:
                return self.config["blink_time"]
            if self._blink_end is not None:
                return max(0.0, self._blink_end - now)
            return 0.0

    # -- warn -----------------------------------------------------------------------------------
    def warn(self, robot, what, cancel=None, urgent=False):
        """Block until ``robot``'s ``what`` motion may start; RatsError on cancel (ABORTED_BY_CORE),
        the wall bound (TIMEOUT) or a stopped clock (HARDWARE). ``urgent`` (a safe state that
        cannot wait for a blink): red at once, no blink, return at once."""
        c, clock = self.config, self.clock
        with self._lock:
            t0 = clock.now()
            s = self._compute(t0)
            if urgent:
                self._blink_start = self._blink_end = None
                self._episode, self._startup = True, False
                self._quiet_since = max(self._quiet_since, t0)
                self._info("signal light: %s announces an urgent %s motion (safe state): red at once" % (robot, what))
                return {"state": self.tick(), "waited": 0.0, "blinked": False}
            blinked = s == GREEN or self._startup
            if blinked:
                self._startup = False
                self._blink_start, self._blink_end = t0, t0 + c["blink_time"]
                self.episodes += 1
                self._info("signal light: %s announces %s motion: yellow for %.1f s" % (robot, what, c["blink_time"]))
            end = self._blink_end
            if end is None:                 # red: inside an episode
                self._quiet_since = max(self._quiet_since, t0)
        self.tick()
        w0 = last_wall = clock.wall()
        last_now = t0
        while end is not None:
            now = clock.now()
            if now >= end - 1e-9:
                break
            wall = clock.wall()
            if cancel is not None and cancel():
                raise RatsError(ErrorCode.ABORTED_BY_CORE, "signal light: warn for %s %s canceled" % (robot, what))
            if now > last_now:
                last_now, last_wall = now, wall
            elif wall - last_wall > c["clock_stall"]:
                raise RatsError(ErrorCode.HARDWARE, "signal light: the clock stopped advancing for %.1f s "
                                "(simulator dead?)" % (wall - last_wall))
            if wall - w0 > c["wall_timeout"]:
                raise RatsError(ErrorCode.TIMEOUT, "signal light: the blink did not end within %.0f s wall time"
                                % c["wall_timeout"])
            clock.sleep(c["period"])
            self.tick()
        with self._lock:
            now = clock.now()
            self._quiet_since = max(self._quiet_since, now)
            s = self._compute(now)
        self.tick()
        return {"state": s, "waited": round(max(0.0, now - t0), 3), "blinked": blinked}

    def _info(self, msg):
        if self._log is not None:
            self._log.info(msg)

    def _warn(self, msg):
        if self._log is not None:
            self._log.warn(msg)


# ---- the member --------------------------------------------------------------------------------
_ID = {"type": "string", "pattern": "^[a-z][a-z0-9_]*$", "maxLength": 64}


class Warn(Action):
    id = "warn"
    description = "announce a motion (robot, what: arm|gripper|base); returns when it may start (5 s yellow blink when idle)"
    schema = {"type": "object", "required": ["robot", "what"], "additionalProperties": False,
              "properties": {"robot": _ID, "what": {"type": "string", "enum": list(MOTIONS)},
                             "urgent": {"type": "boolean", "default": False}}}

    def cost(self, ctx):
        light = self.member.light
        if ctx.params.get("urgent"):
            return 0.0
        return light.blink_remaining() if light is not None else LIGHT_DEFAULTS["blink_time"]

    def execute(self, ctx):
        light = self.member.require_light()
        p = ctx.params
        ctx.feedback(0.0, "announcing %s motion of %s" % (p["what"], p["robot"]))
        out = light.warn(p["robot"], p["what"], ctx.cancel_requested, bool(p.get("urgent", False)))
        ctx.feedback(1.0, "%s may move" % p["robot"])
        return out


class State(Action):
    id = "state"
    description = "the light's state now (green | yellow | red)"
    schema = {"type": "object", "additionalProperties": False, "properties": {}}

    def cost(self, ctx):
        return 0.0

    def execute(self, ctx):
        light = self.member.require_light()
        return {"state": light.tick(), "episodes": light.episodes, "unannounced": light.unannounced}


class SignalLightMember(Member):
    """The RATS member ``signal_light``. ``io``: ``clock``, ``publish(state)``,
    ``start(light)`` (feed readings into ``light.sample``, tick it); ``start``: called with the
    member by :meth:`on_start` (after the node's init_node) to read its ~params and :meth:`attach`
    its ROS I/O (:func:`rats_youbot.ros_io.light.start_light`); None: ``io`` is used at once."""

    def __init__(self, member_id="signal_light", io=None, start=None, config=None):
        super().__init__(member_id, actions=[Warn(self), State(self)])
        self.io = io
        self.start = start
        self.config = dict(config or {})
        self.light = None
        if io is not None and start is None:
            self._start()

    def on_start(self):
        if self.start is not None:
            self.start(self)

    def attach(self, io):
        """Run the light on ``io`` (the ROS side's, once the node is up)."""
        self.io = io
        self._start()

    def _start(self):
        self.light = SignalLight(self.io.clock, self.io.publish, self.config, self.log)
        self.io.start(self.light)

    def require_light(self):
        if self.light is None:
            raise RatsError(ErrorCode.HARDWARE, "%s: not started" % self.id)
        return self.light
