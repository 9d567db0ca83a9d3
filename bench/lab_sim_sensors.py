#!/usr/bin/env python3
"""lab_sim sensors: render time of one 640x480 frame with the eglRenderer plugin vs TinyRenderer,
the cost of turning it into an organized cloud (metric depth, back-projection, noise, bias,
PointCloud2 packing), and one Hokuyo scan. Scene: the default lab (config/lab.yaml), the Hawk's
view and Rose's eye in her start pose. Prints medians over N frames (wall clock, this machine).
"""
import statistics
import sys
import time

import numpy as np
from ros_helpers import clouds

from _results import Emitter, sized


def median_ms(fn, n):
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        out.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(out), min(out)


def main(n=10):
    import rospy
    from lab_sim.world import World
    from lab_sim.sensors import camera, noise
    from lab_sim.sensors.ros_io import make_sensors

    rows = {}
    for kind in (camera.EGL, camera.TINY):
        w = World(seed=1, on_connect=lambda c, k=kind: camera.init_renderer(c, prefer_egl=(k == camera.EGL)))
        got = camera.renderer_of(w.client)
        if got != kind:
            print("renderer %s unavailable (got %s)" % (kind, got))
        cfg = camera.camera_config(w.config["cameras"]["hawk"])
        T = w.camera_pose("hawk")
        camera.render_images(w.client, T, cfg)         # warm-up (EGL context, first upload)
        rows[got + " getCameraImage+linearise hawk"] = median_ms(
            lambda: camera.render_images(w.client, T, cfg), n)
        T_eye = w.link_pose("rose", "eye_rgb_optical_frame")
        rows[got + " getCameraImage+linearise eye"] = median_ms(
            lambda: camera.render_images(w.client, T_eye, cfg), n)
        if kind == camera.EGL:
            rgb, z, _ = camera.render_images(w.client, T, cfg)
            rows["backproject (z -> xyz planes, NaN gating)"] = median_ms(
                lambda: camera.backproject_planes(z, cfg), n)
            planes = camera.backproject_planes(z, cfg)
            dn, ln, bn = noise.noise_configs(w.config["noise"])
            rng = np.random.default_rng(0)
            fx = cfg["fx"]
            rows["depth model (edges, white+correlated, quantization)"] = median_ms(
                lambda: noise.add_depth_noise_planes(planes.copy(), rng, dn, fx), n)
            rows["  (of which: missing pixels at edges)"] = median_ms(
                lambda: noise.depth_edge_mask(planes[2], dn, fx), n)
            rows["  (of which: correlated field)"] = median_ms(
                lambda: noise.correlated_field(planes[2].shape, dn["corr_px"], rng), n)
            white = dict(dn, corr_rel=0.0, disparity_step_px=0.0, edge_jump=0.0, shadow=False)
            rows["  (white sigma(z) alone, the old model)"] = median_ms(
                lambda: noise.add_depth_noise_planes(planes.copy(), rng, white, fx), n)
            rows["  (of which: planes.copy())"] = median_ms(lambda: planes.copy(), n)
            rows["hawk bias field"] = median_ms(
                lambda: noise.apply_hawk_bias_planes(planes.copy(), T, bn), n)
            stamp = rospy.Time(1, 0)
            rows["to_cloud_msg (pack 32 B/point)"] = median_ms(
                lambda: clouds.to_cloud_msg(None, rgb, "hawk_rgb_optical_frame", stamp,
                                            planes=planes), n)
            import io
            msg = clouds.to_cloud_msg(None, rgb, "hawk_rgb_optical_frame", stamp, planes=planes)

            def ser():
                b = io.BytesIO()
                msg.serialize(b)
            rows["genpy serialize (%.1f MB)" % (len(msg.data) / 1e6)] = median_ms(ser, n)

            class Pub(object):
                def get_num_connections(self):
                    return 1

                def publish(self, m):
                    pass
            sens = {s.name: s for s in make_sensors(w, w.config["noise"], rng,
                                                    publisher_factory=lambda t, ty: Pub())}
            hawk = sens["hawk"]
            ticks = iter(range(10 ** 6))
            rows["hawk maybe_publish, full frame (noise on)"] = median_ms(
                lambda: hawk.maybe_publish(next(ticks) * 1.0), n)
            las = sens["laser"]
            rows["laser scan (682 rays, noise on)"] = median_ms(
                lambda: las.maybe_publish(next(ticks) * 1.0), n)
        w.close()
        camera.forget_renderer(w.client)

    print("lab_sim sensors, median / min of %d (ms):" % n)
    for k, (med, mn) in rows.items():
        print("  %-48s %8.1f  %8.1f" % (k, med, mn))
    egl = [v[0] for k, v in rows.items() if k.startswith("egl getCameraImage")]
    tiny = [v[0] for k, v in rows.items() if k.startswith("tiny getCameraImage")]
    out = Emitter("lab_sim_sensors", frames=n, image="640x480")
    for k, (med, mn) in rows.items():
        if not k.startswith("tiny"):
            out(k.strip(), med, "ms median", conditions={"min_ms": mn})
    if egl and tiny:
        print("  TinyRenderer / EGL render time ratio: %.2f" % (statistics.mean(tiny) / statistics.mean(egl)))
        out("getCameraImage+linearise, EGL (mean of hawk and eye)", statistics.mean(egl), "ms median",
            peer="TinyRenderer", peer_value=statistics.mean(tiny),
            ratio=statistics.mean(tiny) / statistics.mean(egl), ratio_of="peer / ours")
    return 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else sized(10, 3)))
