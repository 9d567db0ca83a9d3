"""The install space works on its own (issue 13): `catkin_make install`'s tree, sourced in a fresh
shell with nothing of the source or devel space on any path, brings up the lab with
`roslaunch rats_lab lab.launch`, and `rats members` (the installed console) lists every member
the launch file started.

The install reuses the configured build tree (`make build` ran before `make test`): CMake's
install step with DESTDIR into a temporary directory, so nothing is rebuilt and the workspace's
own `install/` is not touched. The fresh shell is `env -i` with only PATH, HOME and the ROS
network variables.
"""
import fcntl
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from ros_helpers.processes import free_port, stop_group  # noqa: E402

BUILD = os.path.join(ROOT, "build")
INSTALL_TIMEOUT_S = 240
LAB_TIMEOUT_S = 180
ARM_AND_CAMERA_MEMBERS = {"hawk", "eye", "dummy", "rose"}


def install_prefix():
    """CMAKE_INSTALL_PREFIX of the configured build tree (catkin_make: <workspace>/install)."""
    with open(os.path.join(BUILD, "CMakeCache.txt")) as f:
        for line in f:
            if line.startswith("CMAKE_INSTALL_PREFIX:"):
                return line.split("=", 1)[1].strip()
    raise AssertionError("no CMAKE_INSTALL_PREFIX in build/CMakeCache.txt: run make build first")


@pytest.fixture(scope="module")
def install_space():
    if not os.path.exists(os.path.join(BUILD, "CMakeCache.txt")):
        pytest.fail("build/ is not configured: run make build first")
    destdir = tempfile.mkdtemp(prefix="rats_install_")
    log = os.path.join(destdir, "install.log")
    # one build-tree user at a time (the Makefile's lock): the install step writes build/ too
    with open(os.path.join(BUILD, ".build.lock"), "a") as lock, open(log, "w") as out:
        fcntl.flock(lock, fcntl.LOCK_EX)
        proc = subprocess.run(["cmake", "--install", BUILD], env=dict(os.environ, DESTDIR=destdir),
                              stdout=out, stderr=subprocess.STDOUT, timeout=INSTALL_TIMEOUT_S)
    assert proc.returncode == 0, "cmake --install failed, see %s" % log
    prefix = destdir + install_prefix()
    assert os.path.exists(os.path.join(prefix, "setup.bash")), os.listdir(destdir)
    yield prefix
    shutil.rmtree(destdir, ignore_errors=True)


def fresh_shell(prefix, port, home):
    """argv prefix and env of a fresh login-less shell that sources only the install space."""
    env = {"PATH": "/usr/local/bin:/usr/bin:/bin", "HOME": home, "LANG": "C.UTF-8",
           "ROS_HOME": os.path.join(home, "ros"), "ROS_IP": "127.0.0.1", "ROS_HOSTNAME": "127.0.0.1",
           "ROS_MASTER_URI": "http://127.0.0.1:%d" % port}
    return ["bash", "-c", 'source "%s/setup.bash" && exec "$@"' % prefix, "fresh_shell"], env


def run_fresh(prefix, port, home, argv, timeout=60):
    shell, env = fresh_shell(prefix, port, home)
    return subprocess.run(shell + argv, env=env, capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


@pytest.mark.timeout(INSTALL_TIMEOUT_S + 120)
def test_installed_paths_point_into_the_install_space(install_space, tmp_path):
    out = run_fresh(install_space, free_port(), str(tmp_path),
                    [sys.executable, "-c", "import rospkg, lab_sim.sensors, lab_sim.world, youbot_lab_description.geometry, "
                     "rats_lab.scenario, rats_perception.hawk as h; r = rospkg.RosPack(); "
                     "print(r.get_path('lab_sim')); print(lab_sim.world.default_config_path()); "
                     "print(youbot_lab_description.geometry.default_path()); print(rats_lab.scenario.task_file()); "
                     "print(h.default_calibration_file()); print(lab_sim.sensors.__file__)"])
    assert out.returncode == 0, out.stderr
    paths = out.stdout.split()
    assert len(paths) == 6, out.stdout
    for p in paths:
        assert p.startswith(install_space), "%s is not in the install space %s" % (p, install_space)
        assert os.path.exists(p), p


@pytest.mark.timeout(INSTALL_TIMEOUT_S + LAB_TIMEOUT_S + 120)
def test_lab_launch_from_the_install_space_registers_every_member(install_space, tmp_path):
    import rosgraph
    port = free_port()
    shell, env = fresh_shell(install_space, port, str(tmp_path))
    log_path = tmp_path / "roslaunch.log"
    with open(log_path, "w") as log:
        lab = subprocess.Popen(shell + ["roslaunch", "-p", str(port), "rats_lab", "lab.launch", "seed:=1",
                                        "memory_file:=%s" % (tmp_path / "memory.json")],
                               env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                               start_new_session=True)
    try:
        master = rosgraph.Master("/test_install_space", master_uri=env["ROS_MASTER_URI"])
        deadline = time.monotonic() + LAB_TIMEOUT_S
        servers, members, last = set(), {}, ""
        while time.monotonic() < deadline:
            assert lab.poll() is None, "roslaunch ended (%s):\n%s" % (lab.returncode, log_path.read_text()[-4000:])
            try:
                # every node serving a RATS action (/<id>/rats) except the core is a member
                servers = {t.split("/")[1] for t, _ in master.getPublishedTopics("/")
                           if t.endswith("/rats/status")} - {"rats_core"}
            except (OSError, rosgraph.MasterException):
                servers = set()
            if servers >= ARM_AND_CAMERA_MEMBERS:
                out = run_fresh(install_space, port, str(tmp_path), ["rats", "members", "--json"], timeout=30)
                last = out.stdout + out.stderr
                if out.returncode == 0:
                    members = json.loads(out.stdout)["members"]
                    if {m for m, v in members.items() if v["alive"]} >= servers:
                        break
            time.sleep(1.0)
        alive = {m for m, v in members.items() if v["alive"]}
        assert servers >= ARM_AND_CAMERA_MEMBERS, "action servers %s; log:\n%s" % (
            sorted(servers), log_path.read_text()[-4000:])
        assert alive >= servers, "registered %s, serving %s; rats members: %s\nlog:\n%s" % (
            sorted(alive), sorted(servers), last, log_path.read_text()[-4000:])
        text = run_fresh(install_space, port, str(tmp_path), ["rats", "members"], timeout=30).stdout
        for member in servers:
            assert member in text, text
    finally:
        stop_group(lab)
