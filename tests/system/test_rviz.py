"""RViz with the lab's config (issue 13): `roslaunch rats_lab lab.launch rviz:=true` on a virtual
display (Xvfb) for 10 s against the running lab; the screenshot (Xvfb's frame buffer, saved as
test_results/rviz_lab.png) is not blank and RViz logged no error on /rosout.

Skipped (with the reason) only when RViz cannot start at all here: no Xvfb or rviz binary, or
RViz dies on the display/OpenGL before it reaches the master.
"""
import os
import re
import shutil
import struct
import subprocess
import sys
import time

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from ros_helpers.processes import free_port, stop_group  # noqa: E402

START_TIMEOUT_S = 150   # lab + RViz up (loaded 2-core machine)
SHOW_S = 10.0           # the "for 10 s"
GL_TROUBLE = ("GLX", "OpenGL", "cannot connect to X", "could not connect to display", "xcb")


def free_display():
    for n in range(90, 200):
        if not os.path.exists("/tmp/.X%d-lock" % n) and not os.path.exists("/tmp/.X11-unix/X%d" % n):
            return n
    raise RuntimeError("no free X display number in :90..:199")


def read_xwd(path):
    """(H, W, 3) uint8 image of an Xvfb -fbdir frame buffer (XWD, 24/32 bit TrueColor)."""
    with open(path, "rb") as f:
        data = f.read()
    fields = struct.unpack(">25I", data[:100])
    header, width, height = fields[0], fields[4], fields[5]
    bpp, bytes_per_line, ncolors = fields[11], fields[12], fields[19]
    assert bpp == 32, "expected a 32-bit frame buffer, got %d bit" % bpp
    off = header + ncolors * 12
    rows = np.frombuffer(data[off:off + bytes_per_line * height], dtype=np.uint8).reshape(height, bytes_per_line)
    bgra = rows[:, :width * 4].reshape(height, width, 4)
    return bgra[..., 2::-1].copy()  # BGRA (little-endian ZPixmap) -> RGB


@pytest.fixture
def xvfb(tmp_path):
    if shutil.which("Xvfb") is None or shutil.which("rviz") is None:
        pytest.skip("RViz cannot start here: %s not installed (setup/debian-packages.txt lists xvfb, rviz)"
                    % ("Xvfb" if shutil.which("Xvfb") is None else "rviz"))
    n = free_display()
    fbdir = tmp_path / "fb"
    fbdir.mkdir()
    proc = subprocess.Popen(["Xvfb", ":%d" % n, "-screen", "0", "1280x900x24", "-fbdir", str(fbdir),
                             "-nolisten", "tcp"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 20
    while not os.path.exists("/tmp/.X11-unix/X%d" % n) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.1)
    if proc.poll() is not None or not os.path.exists("/tmp/.X11-unix/X%d" % n):
        stop_group(proc)
        pytest.skip("RViz cannot start here: Xvfb :%d did not come up" % n)
    yield ":%d" % n, fbdir / "Xvfb_screen0"
    stop_group(proc)


@pytest.mark.timeout(START_TIMEOUT_S + SHOW_S + 120)
def test_rviz_shows_the_lab_without_errors(xvfb, tmp_path):
    import rosgraph
    import rospy
    from rosgraph_msgs.msg import Log
    display, framebuffer = xvfb
    port = free_port()
    uri = "http://127.0.0.1:%d" % port
    env = dict(os.environ, DISPLAY=display, ROS_MASTER_URI=uri, ROS_HOME=str(tmp_path / "ros"),
               XDG_RUNTIME_DIR=str(tmp_path), LIBGL_ALWAYS_SOFTWARE="1")
    log_path = tmp_path / "roslaunch.log"
    with open(log_path, "w") as log:
        lab = subprocess.Popen(["roslaunch", "-p", str(port), "rats_lab", "lab.launch", "rviz:=true", "seed:=1",
                                "memory_file:=%s" % (tmp_path / "memory.json")],
                               env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                               start_new_session=True)
    try:
        master = rosgraph.Master("/test_rviz", master_uri=uri)
        deadline = time.monotonic() + START_TIMEOUT_S
        rviz_up = False
        while time.monotonic() < deadline and lab.poll() is None:
            try:
                master.lookupNode("/rviz")
                rviz_up = True
                break
            except (OSError, rosgraph.MasterException):
                time.sleep(0.5)
            if re.search(r"\[rviz-\d+\] process has died", log_path.read_text()):
                break
        text = log_path.read_text()
        died = re.search(r"\[rviz-\d+\] process has died", text)
        if not rviz_up and died and any(k in text for k in GL_TROUBLE):
            pytest.skip("RViz cannot start here (display/OpenGL): %s" % text[-1500:])
        assert rviz_up, "RViz did not reach the master within %d s; log:\n%s" % (START_TIMEOUT_S, text[-4000:])

        os.environ["ROS_MASTER_URI"] = uri
        rospy.init_node("test_rviz", anonymous=True, disable_signals=True)
        problems = []
        rospy.Subscriber("/rosout_agg", Log, lambda m: problems.append("%s: %s" % (m.name, m.msg))
                         if m.name == "/rviz" and m.level >= Log.ERROR else None, queue_size=100)
        end = time.monotonic() + SHOW_S
        while time.monotonic() < end:
            assert lab.poll() is None, "the lab ended: %s" % log_path.read_text()[-4000:]
            time.sleep(0.2)
        master.lookupNode("/rviz")  # still there after 10 s
        assert not re.search(r"\[rviz-\d+\] process has died", log_path.read_text()), log_path.read_text()[-4000:]

        img = read_xwd(str(framebuffer))
        try:
            import matplotlib
            matplotlib.use("Agg")
            from matplotlib import pyplot
            out = os.path.join(ROOT, "test_results")
            os.makedirs(out, exist_ok=True)
            pyplot.imsave(os.path.join(out, "rviz_lab.png"), img)
        except ImportError:  # the screenshot file is for people; the checks below use the pixels
            pass
        h, w, _ = img.shape
        view = img[h // 4: 3 * h // 4, w // 3: 5 * w // 6].reshape(-1, 3)  # the 3-D view, right of the panels
        colours = len(np.unique(view, axis=0))
        assert img.reshape(-1, 3).std() > 10, "blank screen"
        assert colours > 30 and view.std() > 3, "the 3-D view is blank (%d colours, std %.1f)" % (colours, view.std())
        assert problems == [], "RViz logged errors:\n" + "\n".join(problems)
    finally:
        stop_group(lab)
