"""Where the receiver grasps in a handover and whether its grasp holds before the giver opens
(issue 17 item 4); no ROS, no I/O - :mod:`rats_youbot.handover` calls it with what the robots know.

Along the giver's tool x axis, from its tool point (m): the held object spans
[δ − l/2, δ + l/2] (δ the giver's grasp offset, memory ``handover/grasp/<giver>``, 0 after a
pickup; l the object's declared length, ``<object>/size[0]``: the pickup puts the tool x along the
long side, and a handover keeps it there), and the giver's fingers cover [−f/2, f/2] (f = one
finger's width along the tool x, the youBot's 16 mm). On each side the object's *free part*
runs from the giver's finger edge f/2 to the object's end. The receiver's fingers (opposed,
parallel) go into the middle of the longer free part: their centre at least ``clearance`` + f/2
beyond the giver's finger edge and, their own edge, at least ``margin`` inside the object's end.
A fixed T_τ (26 mm, the former rule) put the receiver's 16 mm fingers 3.5-4.8 mm past the
60 mm eraser's end in every lab_sim handover measured (ground truth from the runs' bags), and
the fingers closed to 15.1-15.7 mm on the 18 mm eraser; aimed, 18.4-20.0 mm from its centre,
to 14.7-17.0 mm (lab_sim's system test and handover rostest; good grasps close narrower than
the declared width: the contacts give).

The check after the close (:func:`check_grasp`): the receiver holds the object when both
fingers stopped on its side faces - the closed width at most ``below`` narrower than the object's
declared width (the contacts give a little; far narrower: a finger past its end or nothing
between them) and at most ``above`` wider (a finger stopped on something else), each finger
within ``finger_tolerance`` of half of it (one finger stopped early or closed past the object).
A failed check is answered by :func:`next_aims`: the other side's free part when the receiver
fits there (a short side means a long other side), else the same side nearer the giver's
fingers (narrow or nothing) or the same spot again.
"""
import collections

Aim = collections.namedtuple("Aim", "shift side free fits")
Aim.__doc__ = """The receiver's grasp: ``shift`` (m, signed) of its tool point along the giver's tool x
from the giver's tool point; ``side`` ±1; ``free`` (near, far) m: the free part on that side
(distances from the giver's tool point, far < near + f: no room for a finger); ``fits``: the
receiver's finger fits in it with the clearance and the margin."""

Check = collections.namedtuple("Check", "ok kind why")
Check.__doc__ = """The receiver's grasp after its close: ``ok``; ``kind`` ok | nothing | narrow |
wide | uneven | unchecked (no declared width: the holding flag only); ``why`` in words."""


def free_part(length, delta, finger_width, side):
    """(near, far) m from the giver's tool point on ``side`` (+1 / −1 along its tool x): from the
    giver's finger edge to the object's end."""
    return finger_width / 2.0, side * delta + length / 2.0


def aim(length, delta, finger_width, clearance, margin, side=None):
    """The receiver's :class:`Aim` in the middle of the free part on ``side`` (None: the longer
    one, + on a tie): between the nearest centre that keeps ``clearance`` to the giver's finger and
    the farthest that keeps ``margin`` of the object beyond the receiver's finger. A free part too
    short for both: the nearest centre (the fingers never meet; the check tells whether it holds)."""
    if side is None:
        side = 1 if delta >= 0 else -1
    near, far = free_part(length, delta, finger_width, side)
    lo = near + clearance + finger_width / 2.0
    hi = far - margin - finger_width / 2.0
    fits = hi >= lo
    return Aim(side * ((lo + hi) / 2.0 if fits else lo), side, (near, far), fits)


def check_grasp(closed, width, below, above, finger_tolerance):
    """:class:`Check` of a ``gripper_close`` result (``holding``, ``width`` m, ``fingers`` [l, r] m)
    against the object's declared ``width`` (m, between the fingers; None: unchecked): the closed
    width in [width - below, width + above], each finger within ``finger_tolerance`` of width / 2."""
    got = closed.get("width")
    if not closed.get("holding"):
        return Check(False, "nothing", "closed on nothing (width %s m)" % got)
    if width is None or got is None:
        return Check(True, "unchecked", "holding (the object's width unknown: not checked)")
    got = float(got)
    if got < width - below:
        return Check(False, "narrow", "closed to %.1f mm on the %.1f mm wide object: a finger past its end"
                     % (1e3 * got, 1e3 * width))
    if got > width + above:
        return Check(False, "wide", "stopped at %.1f mm on the %.1f mm wide object: a finger on something else"
                     % (1e3 * got, 1e3 * width))
    fingers = closed.get("fingers") or []
    # each finger's inner face from the tool axis against half the width: a few mm apart is the
    # receiver's axis beside the object's mid-plane, more is a finger that stopped before the face
    off = [float(v) - width / 2.0 for v in fingers]
    if off and max(abs(v) for v in off) > finger_tolerance:
        return Check(False, "uneven", "the fingers stopped at %s mm, %.1f mm each on the object: a finger off its side "
                     "face (stopped early or closed past the object)"
                     % ([round(1e3 * float(v), 1) for v in fingers], 5e2 * width))
    return Check(True, "ok", "holding %.1f mm (fingers %s mm) on the %.1f mm wide object"
                 % (1e3 * got, [round(1e3 * float(v), 1) for v in fingers], 1e3 * width))


def next_aims(length, delta, finger_width, clearance, margin, previous, kind):
    """Where to try again after a failed check (:class:`Aim` list, best first; the caller takes
    the first its arm reaches): the other side's free part if the receiver fits there; then the
    same side - for a close on nothing or too narrow (the object ends nearer than its declared
    length and the giver's offset say) half way from the last aim to the nearest centre that keeps
    the clearance to the giver's fingers, else the same spot again."""
    out = []
    other = aim(length, delta, finger_width, clearance, margin, side=-previous.side)
    if other.fits:
        out.append(other)
    lo = previous.free[0] + clearance + finger_width / 2.0
    s = abs(previous.shift)
    if kind in ("nothing", "narrow"):
        s = max(lo, (lo + s) / 2.0)
    out.append(previous._replace(shift=previous.side * s))
    return out


class ReceiverGrasp:
    """One handover's receiver grasp: the current :class:`Aim` (``aim``), the check of each close
    and the re-aims, every attempt in ``record`` (the handover log's ``grasp``) and on ``log(level,
    msg)``. ``cfg``: the handover's keys (``receiver_grasp``, ``tau``, ``finger_width``,
    ``grasp_clearance``, ``grasp_margin``, ``grasp_width_below``, ``grasp_width_above``, ``grasp_finger_tolerance``,
    ``regrasp_attempts``); ``delta``: the giver's grasp offset (m); ``path``, ``size``: the held
    object's memory path and declared [l, w, h] (m; None: unknown - then T_τ and the holding flag,
    as the thesis rule)."""

    def __init__(self, cfg, delta, path, size, log=None):
        self.cfg, self.delta, self.path, self.size = cfg, float(delta), path, size
        self.log = log or (lambda level, msg: None)
        self.aimed = cfg["receiver_grasp"] == "aimed" and size is not None
        self.record = {"rule": cfg["receiver_grasp"] if self.aimed else "tau", "object": path,
                       "size": size, "delta": round(self.delta, 5), "attempts": []}
        if self.aimed:
            self.aim = aim(size[0], self.delta, *self._geometry())
        else:       # thesis 6.6: T_tau; an off-centre giver mirrored through the object's centre
            self.aim = Aim((1 if self.delta >= 0 else -1) * max(float(cfg["tau"]), 2.0 * abs(self.delta)),
                           1 if self.delta >= 0 else -1, None, None)
            if cfg["receiver_grasp"] == "aimed":
                self.log("warn", "handover: the held object's size is unknown (%s): the receiver grasps T_tau "
                         "beside the giver, the grasp is not checked against its width" % (path,))

    def _geometry(self):
        c = self.cfg
        return float(c["finger_width"]), float(c["grasp_clearance"]), float(c["grasp_margin"])

    @property
    def retries(self):
        """Closes allowed after the first."""
        return max(0, int(self.cfg["regrasp_attempts"])) if self.aimed else 0

    def check(self, closed):
        """:class:`Check` of a ``gripper_close`` result, recorded and logged as the next attempt."""
        c = self.cfg
        chk = check_grasp(closed, self.size[1] if self.aimed else None, float(c["grasp_width_below"]),
                          float(c["grasp_width_above"]), float(c["grasp_finger_tolerance"]))
        a = self.aim
        n = len(self.record["attempts"]) + 1
        self.record["attempts"].append({
            "attempt": n, "shift": round(a.shift, 5), "side": a.side, "fits": a.fits,
            "free": None if a.free is None else [round(v, 5) for v in a.free],
            "width": closed.get("width"), "fingers": closed.get("fingers"), "check": chk.kind, "why": chk.why})
        self.log("info" if chk.ok else "warn", "handover grasp attempt %d: the receiver at %+.1f mm along the giver's x "
                 "(free part %s mm%s): %s" % (n, 1e3 * a.shift, "?" if a.free is None else
                                              "%.1f .. %.1f" % tuple(1e3 * v for v in a.free),
                                              "" if a.fits in (None, True) else ", too short for a finger", chk.why))
        return chk

    def next_aims(self, kind):
        """The re-aims after a failed check of ``kind`` (:func:`next_aims`)."""
        return next_aims(self.size[0], self.delta, *self._geometry(), previous=self.aim, kind=kind)
