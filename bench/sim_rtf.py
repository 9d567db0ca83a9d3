#!/usr/bin/env python3
"""lab_sim real-time factor, headless (pybullet DIRECT), real_time_factor:=0 (as fast as possible):

  1. both robots publishing (joint_states, odom, tf, /clock, ground truth), no camera subscribed;
  2. the same with one camera (/hawk/depth_registered/points, rendered at its 5 Hz) subscribed.

Goal (issue 3): >= 3x real time without cameras. Prints both figures. Starts its own roslaunch
(own master on a free port) in its own process group and ends it.
"""
import os
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tools"))
from ros_helpers.processes import free_port  # noqa: E402
from _results import Emitter, sized  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MEASURE_S = float(os.environ.get("SIM_RTF_SECONDS", sized("15", "4")))
GOAL = 3.0


def main():
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_IP="127.0.0.1",
               ROS_HOSTNAME="127.0.0.1")
    env.setdefault("ROS_HOME", os.path.join(ROOT, "test_results", "ros_home"))
    log = open(os.path.join("/tmp", "sim_rtf_%d.log" % port), "w")
    proc = subprocess.Popen(["roslaunch", "-p", str(port), "lab_sim", "sim.launch",
                             "real_time_factor:=0", "noise:=true", "gui:=false", "rviz:=false"],
                            env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    os.environ.update(env)
    try:
        import rospy
        import rosgraph
        from rosgraph_msgs.msg import Clock
        deadline = time.monotonic() + 60
        while not rosgraph.is_master_online() and time.monotonic() < deadline:
            time.sleep(0.2)
        rospy.init_node("bench_sim_rtf", anonymous=True, disable_signals=True)

        def sim_now():
            return rospy.wait_for_message("/clock", Clock, timeout=30).clock.to_sec()

        import xmlrpc.client
        sim_pid = None
        deadline = time.monotonic() + 60
        while sim_pid is None and time.monotonic() < deadline:
            try:
                uri = rosgraph.Master("/bench").lookupNode("/lab_sim")
                sim_pid = int(xmlrpc.client.ServerProxy(uri).getPid("/bench")[2])
            except Exception:  # noqa: BLE001 - node not up yet
                time.sleep(0.5)
        tick = os.sysconf("SC_CLK_TCK")

        def cpu_s():
            with open("/proc/%d/stat" % sim_pid) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / tick

        def measure():
            s0, w0, c0 = sim_now(), time.monotonic(), cpu_s()
            time.sleep(MEASURE_S)
            s1, w1, c1 = sim_now(), time.monotonic(), cpu_s()
            return (s1 - s0) / (w1 - w0), (s1 - s0) / max(1e-6, c1 - c0), (c1 - c0) / (w1 - w0)

        sim_now()
        time.sleep(2.0)  # let robot_state_publishers settle
        rtf_plain = measure()
        topics = dict(rospy.get_published_topics())
        cam = "/hawk/depth_registered/points"
        rtf_cam = None
        if cam in topics:
            from sensor_msgs.msg import PointCloud2
            got = []
            sub = rospy.Subscriber(cam, PointCloud2, lambda m: got.append(m.header.stamp.to_sec()),
                                   queue_size=1, buff_size=2 ** 24)
            time.sleep(2.0)
            rtf_cam = measure()
            sub.unregister()
            cam_rate = ((len(got) - 1) / (got[-1] - got[0])) if len(got) > 2 else 0.0
        load = os.getloadavg()[0]
        print("[sim_rtf] load average %.1f on %d cores (other processes share the CPU)" % (load, os.cpu_count()))
        print("[sim_rtf] real-time factor, no camera subscribed:       %.2fx  (sim s per CPU s of lab_sim: %.2f, "
              "lab_sim uses %.0f %% of a core; goal >= %.1fx: %s)"
              % (rtf_plain[0], rtf_plain[1], 100 * rtf_plain[2], GOAL, "ok" if rtf_plain[0] >= GOAL else "BELOW GOAL"))
        if rtf_cam is None:
            print("[sim_rtf] real-time factor, one camera (hawk) at 5 Hz:  n/a (no %s)" % cam)
        else:
            print("[sim_rtf] real-time factor, one camera (hawk) at 5 Hz:  %.2fx  (sim s per CPU s: %.2f; "
                  "%d clouds, %.1f Hz in sim time)" % (rtf_cam[0], rtf_cam[1], len(got), cam_rate))
        print("[sim_rtf] ratio camera / no camera: %s"
              % ("n/a" if rtf_cam is None else "%.2f" % (rtf_cam[0] / rtf_plain[0])))
        out = Emitter("sim_rtf", measured_s=MEASURE_S, load_1min=round(load, 1))
        out("real-time factor, no camera subscribed", rtf_plain[0], "x real time",
            peer="real time (the thesis' lab: hardware runs at 1x)", peer_value=1.0, ratio=rtf_plain[0],
            ratio_of="sim s / wall s", goal=">= %.1fx" % GOAL, met=rtf_plain[0] >= GOAL,
            conditions={"sim_s_per_cpu_s": rtf_plain[1]})
        if rtf_cam is not None:
            out("real-time factor, hawk camera subscribed (5 Hz)", rtf_cam[0], "x real time",
                peer="no camera subscribed", peer_value=rtf_plain[0], ratio=rtf_cam[0] / rtf_plain[0],
                ratio_of="camera / no camera")
        return 0
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(proc.pid, sig)
                proc.wait(timeout=10)
                break
            except subprocess.TimeoutExpired:
                continue
            except ProcessLookupError:
                break
        log.close()


if __name__ == "__main__":
    sys.exit(main())
