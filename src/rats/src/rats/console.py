"""The ``rats`` console (SPEC §4): talk to the core and the members from a shell.

    rats members                          # registry: members, liveness, actions
    rats actions                          # action ids and who offers them
    rats call MEMBER ACTION [--params JSON] [--timeout S]
    rats run TASKFILE [--timeout S]       # sends the file's CONTENT to /rats_core (may be remote)
    rats check TASKFILE                   # validate a task file against the registry
    rats memory get PATH | set PATH JSON | delete PATH | list [PATH]
    rats watch [--duration S]             # live progress, heartbeats, memory changes

Exit status 0 on success; 1 on a RATS error (the message names the code); 2 on usage errors.

The commands and their arguments are ROS-free; their I/O is ``io`` (on ROS
:class:`rats.ros_io.console.ConsoleIO`, which ``scripts/rats`` runs): ``io.init()`` (no master:
RatsError), ``io.client()`` (a :class:`rats.ros_io.client.RatsClient`), ``io.memory()`` (a
:class:`rats.ros_io.memory_client.CoreMemory`), ``io.watch(duration, on_progress, on_heartbeat,
on_change, started)`` (the three topics until ``duration`` s or Ctrl-C) and ``io.shutdown()``.
"""
import argparse
import json
import sys
import time

from rats_msgs.error_codes import ErrorCode, describe

from rats import names
from rats.errors import RatsError


def _core_call(io, action, params, timeout=None, feedback_cb=None):
    try:
        return io.client().call(names.CORE_NODE, action, params, timeout=timeout, feedback_cb=feedback_cb)
    except RatsError as e:
        if e.code == ErrorCode.UNKNOWN_ACTION and "no RATS member serves" in e.message:
            raise RatsError(e.code, "no RATS core is running (%s)" % e.message)
        raise


def cmd_members(args, io):
    reg = _core_call(io, "members", {}, timeout=10)
    members = reg["members"]
    if args.json:
        print(json.dumps(reg, indent=2, sort_keys=True))
        return 0
    print("core epoch %s, %d member%s" % (reg["epoch"], len(members), "" if len(members) == 1 else "s"))
    for mid in sorted(members):
        m = members[mid]
        state = "LOST" if not m["alive"] else ("busy" if m["busy"] else m.get("state", "idle"))
        print("  %-14s %-6s pid %-7s %-12s %s" % (mid, state, m.get("pid"), m.get("host", ""),
                                                  ", ".join(sorted(m["actions"]))))
    return 0


def cmd_actions(args, io):
    members = _core_call(io, "members", {}, timeout=10)["members"]
    offers = {}
    for mid, m in members.items():
        for aid, a in m["actions"].items():
            offers.setdefault(aid, []).append((mid, a.get("description", "")))
        for tid, t in m["tasks"].items():
            offers.setdefault(tid, []).append((mid, "[task] " + t.get("description", "")))
    for aid in sorted(offers):
        who = sorted(offers[aid])
        print("  %-18s %-24s %s" % (aid, ", ".join(m for m, _ in who), who[0][1]))
    return 0


def _print_feedback(env):
    p = env.get("params", {})
    print("  [%3.0f%%] %s" % (100 * float(p.get("progress", 0)), p.get("message", "")), file=sys.stderr, flush=True)


def cmd_call(args, io):
    try:
        params = json.loads(args.params)
    except ValueError as e:
        raise RatsError(ErrorCode.INVALID_JSON, "--params is not JSON: %s" % e)
    if not isinstance(params, dict):
        raise RatsError(ErrorCode.SCHEMA, "--params must be a JSON object")
    result = io.client().call(args.member, args.action, params, timeout=args.timeout,
                              feedback_cb=None if args.quiet else _print_feedback)
    print(json.dumps(result, indent=2, sort_keys=True))
    return 0


def _read(path):
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except OSError as e:
        raise RatsError(ErrorCode.MISSING_PARAM, "cannot read task file %s: %s" % (path, e))


def cmd_run(args, io):
    text = _read(args.taskfile)
    result = _core_call(io, "run_task", {"task": text}, timeout=args.timeout,
                        feedback_cb=None if args.quiet else _print_feedback)
    print(json.dumps(result, indent=2, sort_keys=True))
    return 0


def cmd_check(args, io):
    result = _core_call(io, "check_task", {"task": _read(args.taskfile)}, timeout=10)
    print("task %s: %d steps, valid" % (result["task"], result["steps"]))
    return 0


def cmd_memory(args, io):
    mem = io.memory()
    if args.op == "get":
        print(json.dumps(mem.get(args.path), indent=2, sort_keys=True))
    elif args.op == "set":
        if args.value is None:
            raise RatsError(ErrorCode.MISSING_PARAM, "rats memory set PATH JSON: the JSON value is missing")
        try:
            value = json.loads(args.value)
        except ValueError as e:
            raise RatsError(ErrorCode.INVALID_JSON, "value is not JSON: %s" % e)
        mem.set(args.path, value)
        print("set %s" % args.path)
    elif args.op == "delete":
        mem.delete(args.path)
        print("deleted %s" % args.path)
    else:
        for p in mem.list(args.path or ""):
            print(p)
    return 0


def cmd_watch(args, io):
    last_state = {}

    def progress(msg):
        try:
            e = json.loads(msg.data)
        except ValueError:
            return
        ev = e.pop("event", "?")
        e.pop("stamp", None)
        print("%s %-12s %s" % (time.strftime("%H:%M:%S"), ev, json.dumps(e, sort_keys=True)), flush=True)

    def heartbeat(msg):
        if last_state.get(msg.member_id) != msg.state:
            last_state[msg.member_id] = msg.state
            print("%s %-12s %s is %s" % (time.strftime("%H:%M:%S"), "heartbeat", msg.member_id, msg.state or "up"), flush=True)

    def change(msg):
        print("%s %-12s %s %s %s" % (time.strftime("%H:%M:%S"), "memory", msg.op, msg.path, msg.json[:200]), flush=True)

    def started():
        print("watching %s, %s, %s (Ctrl-C ends)" % (names.PROGRESS, names.HEARTBEAT, names.MEMORY_CHANGES), flush=True)

    io.watch(args.duration, progress, heartbeat, change, started)
    return 0


def parser():
    p = argparse.ArgumentParser(prog="rats", description="RATS console: members, actions, tasks, memory")
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("members", help="list registered members")
    s.add_argument("--json", action="store_true")
    s.set_defaults(fn=cmd_members)
    sub.add_parser("actions", help="list action ids and who offers them").set_defaults(fn=cmd_actions)
    s = sub.add_parser("call", help="run one action on a member")
    s.add_argument("member")
    s.add_argument("action")
    s.add_argument("--params", default="{}", help="JSON object (default {})")
    s.add_argument("--timeout", type=float, default=None, help="seconds (default: none)")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    s.set_defaults(fn=cmd_call)
    s = sub.add_parser("run", help="run a task file (its content is sent to the core)")
    s.add_argument("taskfile")
    s.add_argument("--timeout", type=float, default=None)
    s.add_argument("-q", "--quiet", action="store_true")
    s.set_defaults(fn=cmd_run)
    s = sub.add_parser("check", help="validate a task file")
    s.add_argument("taskfile")
    s.set_defaults(fn=cmd_check)
    s = sub.add_parser("memory", help="global memory: get|set|delete|list")
    s.add_argument("op", choices=["get", "set", "delete", "list"])
    s.add_argument("path", nargs="?", default="")
    s.add_argument("value", nargs="?", default=None, help="JSON (for set)")
    s.set_defaults(fn=cmd_memory)
    s = sub.add_parser("watch", help="live task progress, heartbeats and memory changes")
    s.add_argument("--duration", type=float, default=None, help="stop after S seconds")
    s.set_defaults(fn=cmd_watch)
    return p


def main(io, argv=None):
    """The console: ``argv`` (default sys.argv[1:]) → exit code, with ``io`` its ROS I/O."""
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    if args.cmd == "memory" and args.op in ("get", "set", "delete") and not args.path:
        print("rats: memory %s needs a PATH" % args.op, file=sys.stderr)
        return 2
    try:
        io.init()
        return args.fn(args, io)
    except RatsError as e:
        print("rats: %s — %s" % (describe(e.code).split(":")[0], e.message), file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    finally:
        io.shutdown()
