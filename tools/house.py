#!/usr/bin/env python3
"""The house's rules (README "Packages depend only downwards"), checked on the source tree.

1. **Dependencies only downwards.** ``MAY_USE`` is the table: each package and the workspace
   packages its code may import, start from a launch file or declare in package.xml; its tests
   may also use ``TESTS_MAY_ALSO_USE``. ``FLOORS`` orders the packages; every entry of the table
   points to a lower floor, so the table itself has no circle.
2. **No import circles and no late imports** between the modules of one package: the modules of
   ``src/<pkg>/src/<pkg>/`` form a graph without a cycle, and no module imports another module of
   its own package inside a function (a late import hides a circle or a slow import).
3. **One name for the ROS side.** Only ``ros_io`` modules (``<pkg>/ros_io.py`` or the subpackage
   ``<pkg>/ros_io/``), test helpers (``testing.py``, ``*_testing.py``) and nodes/scripts import the
   ROS client library (``ROS_CLIENT_MODULES``); everything else stays importable and testable
   without a master.

    python tools/house.py        # prints every problem, exit code 1 if any
"""
import ast
import glob
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import manifests  # noqa: E402  (tools/manifests.py: the package scan and the import parser)

ROOT = manifests.ROOT

# floor -> packages; a package may use packages of lower floors only (and only those MAY_USE names)
FLOORS = [
    ("messages", ["rats_msgs", "brics_actuator", "control_msgs"]),
    ("shared helpers", ["ros_helpers"]),
    ("robot description", ["youbot_lab_description"]),
    ("kinematics", ["rats_ik"]),
    ("simulator, framework", ["lab_sim", "rats"]),
    ("perception", ["rats_perception"]),
    ("robots' members", ["rats_youbot"]),
    ("the lab", ["rats_lab"]),
]

MAY_USE = {
    "rats_msgs": [],
    "brics_actuator": [],
    "control_msgs": [],
    "ros_helpers": [],
    "youbot_lab_description": ["ros_helpers"],
    "rats_ik": ["youbot_lab_description"],
    "lab_sim": ["brics_actuator", "control_msgs", "ros_helpers", "youbot_lab_description"],
    "rats": ["rats_msgs", "ros_helpers"],
    "rats_perception": ["rats", "rats_msgs", "ros_helpers"],
    "rats_youbot": ["rats", "rats_msgs", "brics_actuator", "ros_helpers", "youbot_lab_description", "rats_ik",
                    "rats_perception"],
    "rats_lab": ["rats_msgs", "brics_actuator", "control_msgs", "ros_helpers", "youbot_lab_description", "rats_ik",
                 "lab_sim", "rats", "rats_perception", "rats_youbot"],   # every package below
}

# the simulator stands in for the hardware: the members' lab rostests run against it
TESTS_MAY_ALSO_USE = {
    "rats_msgs": ["brics_actuator", "control_msgs"],   # the wire-identity (md5) tests of the message-only copies
    "rats_perception": ["lab_sim"],
    "rats_youbot": ["lab_sim"],
}

ROS_CLIENT_MODULES = {"rospy", "actionlib", "tf2_ros", "rosgraph", "roslaunch", "rosbag", "message_filters",
                      "rosservice", "rostopic"}


def floor_of():
    return {pkg: i for i, (_, pkgs) in enumerate(FLOORS) for pkg in pkgs}


def check_table():
    """Problems in the table itself: an entry that does not point to a lower floor."""
    floors, problems = floor_of(), []
    for pkg in MAY_USE:
        if pkg not in floors:
            problems.append("house: %s has no floor in FLOORS" % pkg)
    for pkg, deps in list(MAY_USE.items()) + list(TESTS_MAY_ALSO_USE.items()):
        for dep in deps:
            if floors.get(dep, -1) >= floors.get(pkg, -1) and not (pkg in TESTS_MAY_ALSO_USE
                                                                     and dep in TESTS_MAY_ALSO_USE[pkg]
                                                                     and floors.get(dep) == floors.get(pkg)):
                problems.append("house: %s may use %s, which is not on a lower floor" % (pkg, dep))
    return problems


def check_dependencies(root=ROOT):
    """Problems: a workspace package used or declared that the table does not allow."""
    key_map, ws = manifests.load_key_map(root), manifests.workspace_packages(root)
    problems = []
    for name, pkg_dir in sorted(ws.items()):
        if name not in MAY_USE:
            problems.append("%s: not in the house table (tools/house.py MAY_USE, README)" % name)
            continue
        run_ok = set(MAY_USE[name]) | {name}
        test_ok = run_ok | set(TESTS_MAY_ALSO_USE.get(name, []))
        for (key, is_test), where in sorted(manifests.uses(pkg_dir, key_map, ws).items()):
            if key not in ws or key in (test_ok if is_test else run_ok):
                continue
            problems.append("%s: %s %s (%s), which the house table does not allow"
                            % (name, "its tests use" if is_test else "uses", key, ", ".join(sorted(set(where)))))
        pkg = manifests.parse_package(os.path.join(pkg_dir, "package.xml"))
        test_only = {d.name for d in pkg.test_depends}
        run_deps = ({d.name for d in pkg.exec_depends + pkg.build_depends + pkg.build_export_depends}
                    - test_only)
        for dep in sorted(run_deps & set(ws)):
            if dep not in run_ok:
                problems.append("%s: package.xml depends on %s, which the house table does not allow" % (name, dep))
        for dep in sorted(test_only & set(ws)):
            if dep not in test_ok:
                problems.append("%s: package.xml test-depends on %s, which the house table does not allow"
                                % (name, dep))
    return problems


def package_modules(pkg_dir, name):
    """{dotted module name: path} of the package's importable modules (src/<name>/**.py)."""
    base = os.path.join(pkg_dir, "src")
    out = {}
    for path in glob.glob(os.path.join(base, name, "**", "*.py"), recursive=True):
        rel = os.path.relpath(path, base)[:-3].split(os.sep)
        if rel[-1] == "__init__":
            rel = rel[:-1]
        out[".".join(rel)] = path
    return out


def _imports(tree, modname, is_pkg):
    """(target, line, inside a function) for every import of a module: ``import a.b`` gives
    ``a.b``; ``from a import b`` gives ``a.b`` (a module or a name in ``a``)."""
    out = []

    def visit(node, in_func):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import):
                out.extend((a.name, child.lineno, in_func) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    parts = modname.split(".")
                    keep = len(parts) - child.level + (1 if is_pkg else 0)
                    base = ".".join(parts[:keep] + ([child.module] if child.module else []))
                else:
                    base = child.module or ""
                out.extend((base + "." + a.name, child.lineno, in_func) for a in child.names)
            visit(child, in_func or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)))

    visit(tree, False)
    return out


def _resolve(target, modules):
    """The longest package module that ``target`` names (``pkg.mod.Name`` -> ``pkg.mod``)."""
    parts = target.split(".")
    for n in range(len(parts), 0, -1):
        cand = ".".join(parts[:n])
        if cand in modules:
            return cand
    return None


def module_graph(pkg_dir, name):
    """({module: {imported module}}, [late import problems]) within one package."""
    modules = package_modules(pkg_dir, name)
    graph, late = {m: set() for m in modules}, []
    for mod, path in sorted(modules.items()):
        with open(path, encoding="utf-8") as f:
            tree = ast.parse(f.read(), filename=path)
        for target, line, in_func in _imports(tree, mod, path.endswith("__init__.py")):
            dep = _resolve(target, modules)
            if dep is None or dep == mod:
                continue
            graph[mod].add(dep)
            if in_func:
                late.append("%s:%d: late import of %s (import it at the top, or break the circle it hides)"
                            % (os.path.relpath(path, ROOT), line, dep))
    return graph, sorted(set(late))


def cycles(graph):
    """Strongly connected components with more than one module (Tarjan), each sorted."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return sorted(out)


def check_modules(root=ROOT):
    """Problems: import circles and late imports between the modules of one package."""
    problems = []
    for name, pkg_dir in sorted(manifests.workspace_packages(root).items()):
        graph, late = module_graph(pkg_dir, name)
        problems += late
        # a package's __init__ may gather its modules (its API); a module that imports the package
        # itself back closes a circle, and so does any other loop
        for comp in cycles(graph):
            problems.append("%s: import circle %s" % (name, " <-> ".join(comp)))
    return problems


def is_ros_side(mod):
    parts = mod.split(".")
    return "ros_io" in parts or parts[-1] == "testing" or parts[-1].endswith("_testing")


def check_ros_side(root=ROOT):
    """Problems: a module outside the ROS side that imports the ROS client library."""
    problems = []
    for name, pkg_dir in sorted(manifests.workspace_packages(root).items()):
        for mod, path in sorted(package_modules(pkg_dir, name).items()):
            if is_ros_side(mod):
                continue
            with open(path, encoding="utf-8") as f:
                tree = ast.parse(f.read(), filename=path)
            for target, line, _ in _imports(tree, mod, path.endswith("__init__.py")):
                if target.split(".")[0] in ROS_CLIENT_MODULES:
                    problems.append("%s:%d: imports %s outside the package's ros_io (the ROS side)"
                                    % (os.path.relpath(path, root), line, target.split(".")[0]))
    return sorted(set(problems))


def main():
    problems = check_table() + check_dependencies() + check_modules() + check_ros_side()
    for p in problems:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
