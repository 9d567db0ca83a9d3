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

GUARD_DEFAULTS = {
    "member": "rose",        # member id whose heartbeat is watched
    "timeout": 1.0,          # s (wall) of heartbeat silence while moving before the stop
    "moving_speed": 1e-4,    # m/s or rad/s: a twist component above this = the base moves
    "period": 0.05,          # s (wall) between checks
}
# the node's driver topics (nodes/base_guard); relative topics resolve inside /<robot>/
GUARD_TOPIC_DEFAULTS = {
    "robot": "rose",             # (name) namespace of cmd_vel and odom
    "cmd_vel_topic": "cmd_vel",  # geometry_msgs/Twist: where the stop goes
    "odom_topic": "odom",        # nav_msgs/Odometry: whether the base moves
}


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
