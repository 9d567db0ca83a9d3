"""The tidy-up report's picture (`make demo` → demo_report.png): a top view of the lab from a
report dict (:func:`rats_lab.scenario.run`'s ``plot`` and ``metrics``), no ROS.

Drawn: the room and Dummy's table, Dummy's arm base, Rose's start, her planned path (the drive
to the object's legs) and her true (ground truth) and estimated (/rose/pose) paths, Hawk's
estimate and the object's true start, the negotiation's proposals (and Rose's arm base per
round), the handover point, the object's final pose (truth) and its target.
"""
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend)
from matplotlib.patches import Rectangle  # noqa: E402


def _arrow(ax, xyyaw, color, label, length=0.12, lw=3, alpha=1.0):
    x, y, yaw = xyyaw[0], xyyaw[1], xyyaw[-1]
    ax.plot([x - 0.5 * length * math.cos(yaw), x + 0.5 * length * math.cos(yaw)],
            [y - 0.5 * length * math.sin(yaw), y + 0.5 * length * math.sin(yaw)], color=color, lw=lw, label=label, alpha=alpha)


def draw(report, path, title=None):
    """Write the picture of ``report`` to ``path`` (PNG); returns the path."""
    p = report.get("plot") or {}
    mx = report.get("metrics") or {}
    fig, ax = plt.subplots(figsize=(12, 7), dpi=100)
    W, H = (p.get("room") or [5.0, 4.0])[:2]
    ax.add_patch(Rectangle((0, 0), W, H, fill=False, lw=2, color="0.3"))
    t = p.get("table")
    if t:
        (cx, cy), (sx, sy) = t["center"], t["size"]
        ax.add_patch(Rectangle((cx - sx / 2, cy - sy / 2), sx, sy, color="#c8a27a", alpha=0.6, label="Dummy's table"))
    if p.get("dummy_base"):
        ax.plot(*p["dummy_base"], "s", color="saddlebrown", ms=9, label="Dummy's arm base")
    if p.get("rose_start"):
        ax.plot(*p["rose_start"], "o", color="tab:blue", mfc="none", ms=10, label="Rose's start")
    planned = p.get("rose_planned") or []
    if len(planned) > 1:
        ax.plot([q[0] for q in planned], [q[1] for q in planned], "--", color="tab:blue", lw=1.5,
                label="Rose planned (drive to the object)")
    for key, style, label in (("rose_true", "-", "Rose true (ground truth)"), ("rose_estimate", ":", "Rose estimate (/rose/pose)")):
        pts = p.get(key) or []
        if pts:
            ax.plot([q[1] for q in pts], [q[2] for q in pts], style, lw=1.5,
                    color="tab:green" if key == "rose_true" else "tab:orange", label=label)
    obj = p.get("object_true") or []
    if len(obj) > 1:
        ax.plot([q[1] for q in obj], [q[2] for q in obj], "-", color="magenta", lw=0.8, alpha=0.6,
                label="object path (truth)")
    if p.get("object_truth_start"):
        ax.plot(*p["object_truth_start"], "x", color="k", ms=10, mew=2, label="object (truth, start)")
    if p.get("hawk_xy"):
        ax.plot(*p["hawk_xy"], "+", color="tab:red", ms=14, mew=2,
                label="Hawk estimate" + ("" if mx.get("gamma_m") is None else " (γ %.1f cm)" % (100 * mx["gamma_m"])))
    neg = p.get("negotiation") or []
    props = [r for r in neg if r.get("proposal")]
    if props:
        ax.plot([r["proposal"][0] for r in props], [r["proposal"][1] for r in props], "^", color="tab:purple",
                mfc="none", ms=8, label="negotiation proposals (%d round(s))" % len(neg))
        for r in props:
            ax.annotate(str(r["round"]), r["proposal"][:2], textcoords="offset points", xytext=(4, 4), fontsize=7)
    mob = [r["mobile_xy"] for r in neg if r.get("mobile_xy")]
    if mob:
        ax.plot([q[0] for q in mob], [q[1] for q in mob], ".", color="tab:purple", ms=6,
                label="Rose's arm base per round")
    if p.get("handover_point"):
        ax.plot(*p["handover_point"][:2], "*", color="gold", mec="k", ms=16, label="handover point")
    if p.get("target"):
        _arrow(ax, p["target"], "tab:cyan", "target", lw=8, alpha=0.6)
    if p.get("object_final"):
        _arrow(ax, [p["object_final"][0], p["object_final"][1], p["object_final"][3]], "magenta",
               "object final (truth)" + ("" if mx.get("final_error_m") is None else ", %.1f cm off" % (100 * mx["final_error_m"])))
    ax.set_xlim(-0.1, W + 0.1)
    ax.set_ylim(H + 0.1, -0.1)      # +y into the room, drawn downwards: the window wall on top
    ax.set_aspect("equal")
    ax.set_xlabel("map x [m] (along the window wall)")
    ax.set_ylabel("map y [m] (into the room)")
    ax.grid(alpha=0.3)
    if title is None:
        title = "RATS tidy-up: %s, %s; k %s, j %s, ι %s mm" % (
            mx.get("variant", "?"), mx.get("result", "?"), mx.get("k"), mx.get("j"),
            "-" if mx.get("iota_m") is None else "%.2f" % (1000 * mx["iota_m"]))
    ax.set_title(title)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
