"""Goal threads: the actionlib ``ActionServer`` callbacks of members and the core alike (one
thread per goal, cancel events, at-most-once answers for re-sent goal ids)."""
import collections
import threading
import time

from rats.errors import RatsError
from rats.protocol import encode, error_result


class GoalThreads:
    """The actionlib ``ActionServer`` callbacks of members and the core alike.

    Every goal runs in its own thread through ``handle_goal(text, feedback, cancel_event,
    goal_id) -> result envelope`` (an error boundary, never raises); a cancel request sets that
    goal's event. The result ends SUCCEEDED (code 0), PREEMPTED (canceled) or ABORTED.
    ``on_start()`` / ``on_end()`` (optional) run in the goal's thread around it.

    At most once: finished goals are remembered with their results (``keep_s`` seconds, at most
    ``keep_max`` ids, oldest dropped first). actionlib forgets a finished goal after
    ``status_list_timeout``; a client whose result was lost re-sends the same goal id, and that
    id is answered with the stored result instead of running the action again. A goal id that
    arrives again while it still runs is answered with the running goal's result when it ends.
    """

    KEEP_S = 600.0      # s wall a finished goal's result is kept (issue 12: 10 min)
    KEEP_MAX = 10000    # finished goal ids kept at most

    def __init__(self, agent_id, handle_goal, on_start=None, on_end=None, keep_s=KEEP_S, keep_max=KEEP_MAX,
                 clock=time.monotonic, spawn=None):
        self.agent_id = agent_id
        self.handle_goal = handle_goal
        self.on_start = on_start
        self.on_end = on_end
        self.keep_s = float(keep_s)
        self.keep_max = int(keep_max)
        self._clock = clock
        self._spawn = spawn or (lambda fn, *args: threading.Thread(target=fn, args=args, name="rats-goal",
                                                                    daemon=True).start())
        self._cancel = {}
        self._extra = {}                          # goal id -> further handles of a running goal
        self._done = collections.OrderedDict()    # goal id -> (finished at, code, canceled, result text, message)
        self._lock = threading.Lock()

    def _prune(self, now):
        while self._done:
            gid, rec = next(iter(self._done.items()))
            if len(self._done) <= self.keep_max and now - rec[0] <= self.keep_s:
                break
            self._done.popitem(last=False)

    def finished(self, gid):
        """The stored (code, canceled, result text, message) of a finished goal, or None."""
        with self._lock:
            self._prune(self._clock())
            rec = self._done.get(gid)
        return None if rec is None else rec[1:]

    def on_goal(self, handle):
        gid = handle.get_goal_id().id
        with self._lock:
            self._prune(self._clock())
            rec = self._done.get(gid)
            running = gid in self._cancel
            if rec is None and running:
                self._extra.setdefault(gid, []).append(handle)
            elif rec is None:
                ev = threading.Event()
                self._cancel[gid] = ev
        handle.set_accepted()
        if rec is not None:
            self._finish(handle, *rec[1:])
        elif not running:
            self._spawn(self._run, handle, gid, ev)

    def on_cancel(self, handle):
        with self._lock:
            ev = self._cancel.get(handle.get_goal_id().id)
        if ev is not None:
            ev.set()

    @staticmethod
    def _finish(handle, code, canceled, text, message):
        from rats_msgs.msg import RatsResult
        msg = RatsResult(json=text)
        try:
            if code == 0:
                handle.set_succeeded(msg)
            elif canceled:
                handle.set_canceled(msg, message)
            else:
                handle.set_aborted(msg, message)
        except Exception:   # a handle actionlib already dropped: nothing left to tell
            pass

    def _run(self, handle, gid, ev):
        from rats_msgs.msg import RatsFeedback

        def feedback(env):
            try:
                handle.publish_feedback(RatsFeedback(json=encode(env)))
            except Exception:
                pass

        if self.on_start is not None:
            self.on_start()
        rec = None
        try:
            env = self.handle_goal(handle.get_goal().json, feedback, ev, gid)
            try:
                text = encode(env)
            except RatsError as e:
                env = error_result(self.agent_id, env["header"]["action_id"], e.code, "result: " + e.message, gid)
                text = encode(env)
            code = env["header"].get("error_code", 0)
            rec = (code, code != 0 and ev.is_set(), text, env["header"].get("error_message", ""))
            with self._lock:   # stored before the result goes out: a re-send can never run it again
                self._done[gid] = (self._clock(),) + rec
                self._prune(self._clock())
            self._finish(handle, *rec)
        finally:
            with self._lock:
                self._cancel.pop(gid, None)
                extra = self._extra.pop(gid, [])
            for h in extra:
                if rec is not None:
                    self._finish(h, *rec)
            if self.on_end is not None:
                self.on_end()
