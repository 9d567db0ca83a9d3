#!/usr/bin/env python3
"""Cross-check what each package uses against what its package.xml declares (issue 13).

A package *uses* what its Python imports (ast over ``src/``, ``nodes/``, ``scripts/``, ``test/``)
and its launch and rostest files start (``<node pkg=>``, ``<test pkg=>``, ``$(find pkg)``). Each
use maps to a rosdep key — a workspace package or a ROS package by its own name, anything else
through ``python_modules`` in ``setup/rosdep-keys.yaml`` — and must be declared: code outside
``test/`` by ``<depend>``/``<exec_depend>``, tests by those or ``<test_depend>``. The keys then
have to agree with ``setup/debian-packages.txt`` and ``setup/requirements.txt`` (through the
checked-in key map: rosdep's database is not available offline).

    python tools/manifests.py            # prints every problem, exit code 1 if any
"""
import argparse
import ast
import glob
import os
import re
import sys
import xml.etree.ElementTree as ET

import yaml
from catkin_pkg.package import parse_package

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KEY_MAP = os.path.join("setup", "rosdep-keys.yaml")
FIND = re.compile(r"\$\(find\s+([A-Za-z0-9_]+)\)")


def load_key_map(root=ROOT):
    with open(os.path.join(root, KEY_MAP)) as f:
        data = yaml.safe_load(f)
    for section in ("python_modules", "debian", "pip", "tools"):
        data.setdefault(section, {} if section != "tools" else [])
    return data


def workspace_packages(root=ROOT):
    """{package name: package directory} of src/*/package.xml."""
    out = {}
    for xml in sorted(glob.glob(os.path.join(root, "src", "*", "package.xml"))):
        out[parse_package(xml).name] = os.path.dirname(xml)
    return out


def is_python_script(path):
    if path.endswith(".py"):
        return True
    try:
        with open(path, "rb") as f:
            first = f.readline()
        return first.startswith(b"#!") and b"python" in first
    except OSError:
        return False


def python_files(pkg_dir):
    """(path, is_test) for the package's Python sources, nodes, scripts and tests (not setup.py)."""
    out = []
    for path in glob.glob(os.path.join(pkg_dir, "**", "*"), recursive=True):
        rel = os.path.relpath(path, pkg_dir)
        if not os.path.isfile(path) or rel == "setup.py" or "__pycache__" in rel:
            continue
        top = rel.split(os.sep)[0]
        if top in ("nodes", "scripts") or (path.endswith(".py") and top in ("src", "test")):
            if is_python_script(path):
                out.append((path, top == "test"))
    return sorted(out)


def imports_of(path):
    """Top-level module names imported by one Python file (absolute imports only)."""
    with open(path, encoding="utf-8") as f:
        tree = ast.parse(f.read(), filename=path)
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def launch_uses(path):
    """Packages a launch or rostest file starts or finds: <node|test pkg=...> and $(find pkg)."""
    root = ET.parse(path).getroot()
    pkgs = set()
    for el in root.iter():
        if el.tag in ("node", "test") and el.get("pkg"):
            pkgs.add(el.get("pkg"))
        for value in el.attrib.values():
            pkgs.update(FIND.findall(value))
        if el.text:
            pkgs.update(FIND.findall(el.text))
    return pkgs


def launch_files(pkg_dir):
    """(path, is_test) for the package's *.launch and *.test files."""
    out = []
    for path in glob.glob(os.path.join(pkg_dir, "**", "*.launch"), recursive=True) + \
            glob.glob(os.path.join(pkg_dir, "**", "*.test"), recursive=True):
        rel = os.path.relpath(path, pkg_dir)
        out.append((path, rel.split(os.sep)[0] == "test" or path.endswith(".test")))
    return sorted(out)


def is_local(module, path, pkg_dir):
    """A module next to the importing file, a test helper in the package's test/ tree (a debug
    script may reuse a rostest's module), or one of the package's own modules."""
    dirs = [os.path.dirname(path), os.path.join(pkg_dir, "src")]
    if os.path.relpath(path, pkg_dir).split(os.sep)[0] == "test":
        dirs += sorted(d for d in glob.glob(os.path.join(pkg_dir, "test", "**", ""), recursive=True))
    for d in dirs:
        if os.path.exists(os.path.join(d, module + ".py")) or os.path.isdir(os.path.join(d, module)):
            return True
    return False


def key_of(module, key_map, ws_pkgs):
    if module in sys.stdlib_module_names:
        return None
    if module in ws_pkgs or module in key_map["debian"] or module in key_map["pip"]:
        return module
    return key_map["python_modules"].get(module, "")


def uses(pkg_dir, key_map, ws_pkgs):
    """{(key, is_test): [where]} for one package; key '' = a module with no known key."""
    found = {}
    for path, is_test in python_files(pkg_dir):
        for module in imports_of(path):
            if is_local(module, path, pkg_dir):
                continue
            key = key_of(module, key_map, ws_pkgs)
            if key is None:
                continue
            found.setdefault((key or "?" + module, is_test), []).append(os.path.relpath(path, pkg_dir))
    for path, is_test in launch_files(pkg_dir):
        for pkg in launch_uses(path):
            found.setdefault((pkg, is_test), []).append(os.path.relpath(path, pkg_dir))
    return found


def declared(pkg):
    def names(deps):
        return {d.name for d in deps}
    run = names(pkg.exec_depends)
    return {
        "run": run,
        "test": run | names(pkg.test_depends),
        "all": (run | names(pkg.test_depends) | names(pkg.build_depends) | names(pkg.buildtool_depends)
                | names(pkg.build_export_depends) | names(pkg.doc_depends)),
    }


def check_imports(root=ROOT):
    """Problems: a use a package.xml does not declare, or an import with no rosdep key."""
    key_map, ws = load_key_map(root), workspace_packages(root)
    problems = []
    for name, pkg_dir in ws.items():
        pkg = parse_package(os.path.join(pkg_dir, "package.xml"))
        have = declared(pkg)
        for (key, is_test), where in sorted(uses(pkg_dir, key_map, ws).items()):
            if key == name:
                continue
            files = ", ".join(sorted(set(where)))
            if key.startswith("?"):
                problems.append("%s: import %s (%s) has no rosdep key: add it to %s python_modules"
                                % (name, key[1:], files, KEY_MAP))
            elif key not in (have["test"] if is_test else have["run"]):
                tag = "test_depend" if is_test else "exec_depend"
                problems.append("%s: package.xml lacks <%s>%s</%s> (used by %s)" % (name, tag, key, tag, files))
    return problems


def list_file(path):
    with open(path) as f:
        return [line.split("#")[0].split()[0] for line in f if line.split("#")[0].strip()]


def pip_names(path):
    return [re.split(r"[<>=!~\[; ]", line, 1)[0].lower() for line in list_file(path)]


def check_system_lists(root=ROOT):
    """Problems: a manifest key without an install route, or the package lists out of step."""
    key_map, ws = load_key_map(root), workspace_packages(root)
    debian = list_file(os.path.join(root, "setup", "debian-packages.txt"))
    pip = pip_names(os.path.join(root, "setup", "requirements.txt"))
    problems, reached = [], set()
    for name, pkg_dir in ws.items():
        for key in sorted(declared(parse_package(os.path.join(pkg_dir, "package.xml")))["all"] - set(ws)):
            if key in key_map["debian"]:
                for deb in key_map["debian"][key]:
                    reached.add(deb)
                    if deb not in debian:
                        problems.append("%s: key %s needs Debian package %s, missing from setup/debian-packages.txt"
                                        % (name, key, deb))
            elif key in key_map["pip"]:
                for req in key_map["pip"][key]:
                    if req.lower() not in pip:
                        problems.append("%s: key %s needs pip package %s, missing from setup/requirements.txt"
                                        % (name, key, req))
            else:
                problems.append("%s: rosdep key %s is not in %s (debian or pip)" % (name, key, KEY_MAP))
    for deb in debian:
        if deb not in reached and deb not in key_map["tools"]:
            problems.append("setup/debian-packages.txt: %s is needed by no package.xml key and not listed "
                            "under tools in %s" % (deb, KEY_MAP))
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--root", default=ROOT)
    args = parser.parse_args()
    problems = check_imports(args.root) + check_system_lists(args.root)
    for p in problems:
        print(p)
    print("%d problem(s)" % len(problems))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
