"""Small pybullet scenes and poses for testing and benchmarking the sensors without the lab."""
import numpy as np
import pybullet as p

from lab_sim.sensors import camera


def look_at(eye, target, up=(0.0, 0.0, 1.0)):
    """4x4 pose in map of an optical frame (z forward, x right, y down) at ``eye`` looking at
    ``target``."""
    eye = np.asarray(eye, dtype=np.float64)
    z = np.asarray(target, dtype=np.float64) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: view direction parallel to up")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


def pose(xyz, yaw=0.0):
    """4x4 pose: translation ``xyz``, rotation ``yaw`` about z."""
    T = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = xyz
    return T


def add_box(client, center, half_extents, rgba=(0.6, 0.6, 0.6, 1.0), yaw=0.0):
    """A static box; returns its body id."""
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half_extents, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half_extents, rgbaColor=rgba,
                              physicsClientId=client)
    return p.createMultiBody(0, col, vis, center, p.getQuaternionFromEuler([0, 0, yaw]),
                             physicsClientId=client)


def build_room(client, size_x=5.0, size_y=4.0, height=1.0, thickness=0.1):
    """Floor (top at z = 0) over [0, size_x] x [0, size_y] and four walls whose inner faces are
    x = 0, x = size_x, y = 0, y = size_y. Returns {name: body id}."""
    t = thickness
    grey, wall = (0.5, 0.5, 0.5, 1.0), (0.85, 0.85, 0.8, 1.0)
    return {
        "floor": add_box(client, [size_x / 2, size_y / 2, -t / 2],
                         [size_x / 2 + t, size_y / 2 + t, t / 2], grey),
        "wall_x0": add_box(client, [-t / 2, size_y / 2, height / 2], [t / 2, size_y / 2, height / 2], wall),
        "wall_x1": add_box(client, [size_x + t / 2, size_y / 2, height / 2],
                           [t / 2, size_y / 2, height / 2], wall),
        "wall_y0": add_box(client, [size_x / 2, -t / 2, height / 2], [size_x / 2, t / 2, height / 2], wall),
        "wall_y1": add_box(client, [size_x / 2, size_y + t / 2, height / 2],
                           [size_x / 2, t / 2, height / 2], wall),
    }


def connect(prefer_egl=True):
    """A DIRECT pybullet client with the renderer set up; returns (client, renderer kind)."""
    client = p.connect(p.DIRECT)
    kind = camera.init_renderer(client, prefer_egl=prefer_egl)
    return client, kind


def disconnect(client):
    camera.forget_renderer(client)
    p.disconnect(physicsClientId=client)


def rgb_to_hsv(rgb):
    """uint8 (..., 3) -> float (..., 3): h in degrees [0, 360), s and v in [0, 1]."""
    c = np.asarray(rgb, dtype=np.float64) / 255.0
    r, g, b = c[..., 0], c[..., 1], c[..., 2]
    mx, mn = c.max(axis=-1), c.min(axis=-1)
    d = mx - mn
    h = np.zeros_like(mx)
    safe = np.where(d > 0, d, 1.0)
    h = np.where(mx == b, (r - g) / safe + 4.0, h)
    h = np.where(mx == g, (b - r) / safe + 2.0, h)
    h = np.where(mx == r, ((g - b) / safe) % 6.0, h)   # last: red wins ties
    h = np.where(d > 0, h * 60.0, 0.0) % 360.0
    s = np.where(mx > 0, d / np.where(mx > 0, mx, 1.0), 0.0)
    return np.stack([h, s, mx], axis=-1)
