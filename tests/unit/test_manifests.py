"""Every package.xml declares what its code imports and its launch files start (issue 13):
catkin_lint --strict is clean, the import/launch cross-check finds nothing missing, and the
manifests agree with setup/debian-packages.txt and setup/requirements.txt."""
import importlib.util
import os
import shutil
import subprocess
import sys
import textwrap

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
spec = importlib.util.spec_from_file_location("manifests", os.path.join(ROOT, "tools", "manifests.py"))
manifests = importlib.util.module_from_spec(spec)
spec.loader.exec_module(manifests)


def test_catkin_lint_strict_is_clean():
    proc = subprocess.run([sys.executable, "-m", "catkin_lint", "--strict", "--offline", "--color", "never",
                           os.path.join(ROOT, "src")], capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "found 0 problems" in proc.stderr + proc.stdout


def test_every_import_and_launched_package_is_declared():
    problems = manifests.check_imports(ROOT)
    assert problems == [], "\n".join(problems)


def test_manifest_keys_agree_with_the_debian_and_pip_lists():
    problems = manifests.check_system_lists(ROOT)
    assert problems == [], "\n".join(problems)


# ---- the checker itself, on a throw-away workspace -----------------------------------------
PACKAGE_XML = """<?xml version="1.0"?>
<package format="2">
  <name>{name}</name><version>0.0.1</version><description>d</description>
  <maintainer email="dev@example.org">m</maintainer><license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  {deps}
</package>
"""


@pytest.fixture
def ws(tmp_path):
    os.makedirs(tmp_path / "setup")
    shutil.copy(os.path.join(ROOT, manifests.KEY_MAP), tmp_path / "setup")
    (tmp_path / "setup" / "debian-packages.txt").write_text("catkin\npython3-rospy\npython3-numpy\n")
    (tmp_path / "setup" / "requirements.txt").write_text("pytest==1.0\n")

    def make(name, deps, files):
        pkg = tmp_path / "src" / name
        os.makedirs(pkg)
        (pkg / "package.xml").write_text(PACKAGE_XML.format(name=name, deps=deps))
        for rel, text in files.items():
            os.makedirs(os.path.dirname(pkg / rel), exist_ok=True)
            (pkg / rel).write_text(textwrap.dedent(text))
    make.root = str(tmp_path)
    return make


def test_checker_names_an_undeclared_import_and_launch_package(ws):
    ws("demo", "<exec_depend>rospy</exec_depend>", {
        "src/demo/core.py": "import os\nimport rospy\nimport numpy as np\nfrom . import x\nfrom demo import y\n",
        "nodes/run": "#!/usr/bin/env python3\nimport yaml\n",
        "launch/a.launch": '<launch><include file="$(find other_pkg)/launch/b.launch"/>'
                           '<node pkg="robot_state_publisher" type="robot_state_publisher" name="r"/></launch>',
        "test/unit/test_core.py": "import pytest\nimport helper\n",
        "test/unit/helper.py": "import totally_unknown_mod\n",
    })
    problems = manifests.check_imports(ws.root)
    text = "\n".join(problems)
    assert "demo: package.xml lacks <exec_depend>python3-numpy</exec_depend> (used by src/demo/core.py)" in text
    assert "<exec_depend>python3-yaml</exec_depend> (used by nodes/run)" in text
    assert "<exec_depend>other_pkg</exec_depend> (used by launch/a.launch)" in text
    assert "<exec_depend>robot_state_publisher</exec_depend>" in text
    assert "<test_depend>python3-pytest</test_depend> (used by test/unit/test_core.py)" in text
    assert "import totally_unknown_mod (test/unit/helper.py) has no rosdep key" in text
    assert "rospy" not in text.replace("python3-rospkg", "")  # declared: no complaint
    assert "helper" not in text.split("totally_unknown_mod")[0]  # a sibling module is local
    assert len(problems) == 6, text


def test_a_test_helper_elsewhere_in_test_is_local_but_not_for_package_code(ws):
    ws("demo", "<exec_depend>rospy</exec_depend><test_depend>python3-pytest</test_depend>", {
        "test/rostest/test_lab.py": "import rospy\n",
        "test/debug/loop.py": "import test_lab\n",          # a debug script reusing a rostest's module
        "src/demo/a.py": "import test_lab\n",               # package code may not lean on test files
    })
    assert manifests.check_imports(ws.root) == [
        "demo: import test_lab (src/demo/a.py) has no rosdep key: add it to setup/rosdep-keys.yaml python_modules"]


def test_checker_accepts_test_only_deps_in_test_depend(ws):
    ws("demo", "<exec_depend>rospy</exec_depend><test_depend>python3-pytest</test_depend>",
       {"test/unit/test_a.py": "import pytest, rospy\n", "src/demo/a.py": "import rospy\n"})
    assert manifests.check_imports(ws.root) == []
    # ... but a test_depend does not cover code outside test/
    ws("demo2", "<test_depend>rospy</test_depend>", {"src/demo2/a.py": "import rospy\n"})
    assert manifests.check_imports(ws.root) == [
        "demo2: package.xml lacks <exec_depend>rospy</exec_depend> (used by src/demo2/a.py)"]


def test_checker_holds_manifests_and_package_lists_together(ws):
    ws("demo", "<exec_depend>rospy</exec_depend><exec_depend>python3-yaml</exec_depend>"
               "<exec_depend>no_such_key</exec_depend><test_depend>python3-pytest</test_depend>"
               "<test_depend>python3-hypothesis</test_depend>", {})
    problems = manifests.check_system_lists(ws.root)
    text = "\n".join(problems)
    assert "demo: key python3-yaml needs Debian package python3-yaml, missing from setup/debian-packages.txt" in text
    assert "demo: key python3-hypothesis needs pip package hypothesis, missing from setup/requirements.txt" in text
    assert "demo: rosdep key no_such_key is not in setup/rosdep-keys.yaml" in text
    assert "setup/debian-packages.txt: python3-numpy is needed by no package.xml key" in text
    assert "pytest" not in text and "rospy" not in text and "catkin" not in text
    assert len(problems) == 4, text
