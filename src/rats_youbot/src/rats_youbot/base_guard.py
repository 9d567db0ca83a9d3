"""base_guard's logic (no ROS): stop Rose's base when her member falls silent while it moves.

SPEC §10: a killed member could leave the base driving (the youBot driver has no cmd_vel
timeout). ``BaseGuard`` watches the member's heartbeats (``/rats/heartbeat``, member ``rose``)
and the odometry's twist; when no heartbeat came for ``timeout`` s (wall) while the twist is
not zero, ``tick()`` sends zero velocity (and keeps sending it every tick until the odometry is
still) and logs once per such episode. It never sends anything else, and nothing before the
member's first heartbeat (a base driven by someone else is not its business).

    g = BaseGuard(send_zero, wall=time.monotonic, log=print, member="rose", timeout=1.0)
    g.on_heartbeat("rose"); g.on_odom((vx, vy, wz)); g.tick()   # → True when it sent a stop
"""
from ros_helpers import params

# config/base_guard.yaml: every ~param of nodes/base_guard, its unit (member, timeout, moving_speed, period;
# the driver topics robot, cmd_vel_topic, odom_topic - relative ones resolve inside /<robot>/)
GUARD_DEFAULTS = params.declared("rats_youbot", "base_guard")


class BaseGuard:
    def __init__(self, send_zero, wall, log=None, member="rose", timeout=1.0, moving_speed=1e-4):
        self.send_zero = send_zero
        self.wall = wall
        self.log = log or (lambda msg: None)
        self.member = member
        self.timeout = float(timeout)
        self.moving_speed = float(moving_speed)
        self.last_heartbeat = None
        self.moving = False
        self.stops = 0          # zero-velocity messages sent
        self.episodes = 0       # silent-while-moving episodes
        self._in_episode = False

    def on_heartbeat(self, member_id):
        if member_id == self.member:
            self.last_heartbeat = self.wall()
            if self._in_episode:
                self.log("base_guard: %s's heartbeat is back" % self.member)
            self._in_episode = False

    def on_odom(self, twist):
        self.moving = any(abs(float(v)) > self.moving_speed for v in twist)

    def silent_for(self):
        return None if self.last_heartbeat is None else self.wall() - self.last_heartbeat

    def tick(self):
        """Check once; True if a zero velocity was sent."""
        silent = self.silent_for()
        if silent is None or silent <= self.timeout or not self.moving:
            return False
        self.send_zero()
        self.stops += 1
        if not self._in_episode:
            self._in_episode = True
            self.episodes += 1
            self.log("base_guard: no heartbeat from member %s for %.1f s while the base moves: sent zero velocity"
                     % (self.member, silent))
        return True
