"""The signal light's lamp in the lab (no ROS): a visual-only column on Dummy's table whose colour
follows the state the signal_light member publishes on /signal_light/state (SPEC §4, §10).

Visible in the pybullet GUI and in the camera images; it has no collision shape, so it never
blocks an arm or the base. ``green`` and ``red`` are steady, ``yellow`` blinks (on/off every
``blink_period``/2 s of sim time); any other state (no light running yet) is a dark grey.

    lamp = Lamp(client, config.get("lamp"))   # lab.yaml's `lamp` section (defaults below)
    lamp.set_state("yellow")                  # any thread (the bridge's subscriber)
    lamp.step(sim_time)                       # the physics thread: recolours only on a change
"""
import pybullet as pb

LAMP_DEFAULTS = {
    "xyz": [2.3, 3.75, 0.40],   # m in map: centre of the column's foot (on Dummy's table, out of Hawk's view)
    "radius": 0.03,             # m
    "height": 0.20,             # m
    "blink_period": 0.5,        # s sim time: one on + off cycle of the yellow blink
    "colors": {"green": [0.1, 0.9, 0.1, 1.0], "yellow": [1.0, 0.85, 0.0, 1.0], "red": [0.95, 0.05, 0.05, 1.0],
               "off": [0.15, 0.15, 0.15, 1.0]},
}


class Lamp:
    def __init__(self, client, config=None):
        cfg = dict(LAMP_DEFAULTS, **(config or {}))
        cfg["colors"] = dict(LAMP_DEFAULTS["colors"], **(cfg.get("colors") or {}))
        self.config = cfg
        self.client = client
        self.state = "off"
        self._rgba = None
        x, y, z = (float(v) for v in cfg["xyz"])
        h = float(cfg["height"])
        vis = pb.createVisualShape(pb.GEOM_CYLINDER, radius=float(cfg["radius"]), length=h,
                                   rgbaColor=cfg["colors"]["off"], physicsClientId=client)
        self.body = pb.createMultiBody(0, -1, vis, [x, y, z + h / 2], physicsClientId=client)

    def set_state(self, state):
        self.state = str(state)

    def color(self, sim_time):
        """The rgba the lamp shows at ``sim_time`` for the current state."""
        c = self.config["colors"]
        s = self.state
        if s == "yellow":
            period = max(1e-3, float(self.config["blink_period"]))
            return c["yellow"] if (sim_time % period) < period / 2 else c["off"]
        return c.get(s, c["off"]) if s in ("green", "red") else c["off"]

    def step(self, sim_time):
        rgba = list(self.color(sim_time))
        if rgba != self._rgba:
            pb.changeVisualShape(self.body, -1, rgbaColor=rgba, physicsClientId=self.client)
            self._rgba = rgba
