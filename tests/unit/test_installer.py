"""The installer fails with a message that says what to do (no root, no network, no python).

Runs setup/install.sh against shims of dpkg-query / id / sudo / apt-get on PATH, so nothing is
installed and no network is used."""
import os
import stat
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
INSTALL = os.path.join(ROOT, "setup", "install.sh")


def shim(d, name, body):
    path = os.path.join(d, name)
    with open(path, "w") as f:
        f.write("#!/bin/sh\n" + body + "\n")
    os.chmod(path, os.stat(path).st_mode | stat.S_IEXEC)


def run(tmp_path, extra_env=None, **shims):
    d = tmp_path / "bin"
    d.mkdir()
    for name, body in shims.items():
        shim(str(d), name.replace("_", "-"), body)
    env = dict(os.environ, PATH="%s:%s" % (d, os.environ["PATH"]), VENV=str(tmp_path / "venv"))
    env.update(extra_env or {})
    p = subprocess.run(["bash", INSTALL], env=env, capture_output=True, text=True, timeout=60)
    return p.returncode, p.stdout + p.stderr


def test_missing_packages_without_root_say_how(tmp_path):
    rc, out = run(tmp_path, dpkg_query="echo un", id="echo 1000", sudo="exit 1")
    assert rc != 0
    assert "needs root" in out and "sudo make setup" in out and "apt-get install" in out


def test_no_network_says_check_network(tmp_path):
    rc, out = run(tmp_path, dpkg_query="echo un", id="echo 0",
                  apt_get="echo 'Temporary failure resolving deb.debian.org' >&2; exit 100")
    assert rc != 0
    assert "apt-get update' failed" in out and "check the network" in out


def test_package_install_failure_names_packages(tmp_path):
    rc, out = run(tmp_path, dpkg_query="echo un", id="echo 0",
                  apt_get='[ "$1" = "update" ] || [ "$1" = "-qq" ] && exit 0; exit 100')
    assert rc != 0
    assert "'apt-get install' failed for:" in out and "ros-core-dev" in out
    assert "setup/debian-packages.txt" in out


def test_missing_system_python_says_what_to_install(tmp_path):
    rc, out = run(tmp_path, extra_env={"SYSTEM_PYTHON": "/nonexistent/python3"},
                  dpkg_query="echo ii", id="echo 0")
    assert rc != 0
    assert "/nonexistent/python3 not found" in out and "apt-get install python3" in out
    assert not (tmp_path / "venv").exists()


def test_every_listed_package_is_one_name_per_line():
    with open(os.path.join(ROOT, "setup", "debian-packages.txt")) as f:
        names = [l.split("#")[0].strip() for l in f if l.split("#")[0].strip()]
    assert names and all(len(n.split()) == 1 for n in names)
    assert len(names) == len(set(names)), "duplicate package names"
    for required in ("ros-core-dev", "catkin", "python3-rospy", "libpcl-dev", "liborocos-kdl-dev",
                     "pybind11-dev", "python3-venv"):
        assert required in names
