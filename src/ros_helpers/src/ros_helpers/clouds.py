"""The organized XYZRGB cloud of an XTion-like depth camera as sensor_msgs/PointCloud2 (numpy;
the message classes are imported only by ``to_cloud_msg``), the one builder of such clouds (the
simulator's cameras and rats_perception's synthetic clouds both use it).

``to_cloud_msg`` packs the arrays like openni2 / depth_image_proc's registered cloud:
fields x, y, z (float32, offsets 0, 4, 8) and rgb (float32 bit pattern of the uint32
0x00RRGGBB, offset 16), point_step 32, row_step 32 * W, height H, width W, is_dense False,
little-endian.  The 32-byte point has the memory layout of pcl::PointXYZRGB (offset 12 holds
1.0f, 20..31 are zero), so a PCL consumer can copy it as is. Every point carries its pixel's
colour, NaN points included (as depth_image_proc does).
"""
import numpy as np

POINT_STEP = 32
OFFSET_X, OFFSET_Y, OFFSET_Z, OFFSET_RGB = 0, 4, 8, 16


def pack_points(xyz, rgb, planes=None):
    """xyz (H, W, 3) float32 (or ``planes`` (3, H, W)) + rgb (H, W, 3) uint8 -> bytes, 32 bytes
    per point (see the module doc)."""
    rgb = np.asarray(rgb, dtype=np.uint8)
    if planes is None:
        xyz = np.asarray(xyz, dtype=np.float32)
        if xyz.ndim != 3 or xyz.shape[2] != 3 or rgb.shape != xyz.shape:
            raise ValueError("pack_points needs xyz (H, W, 3) and rgb of the same shape, got %s and %s"
                             % (xyz.shape, rgb.shape))
    else:
        if planes.ndim != 3 or planes.shape[0] != 3 or rgb.shape != planes.shape[1:] + (3,):
            raise ValueError("pack_points needs planes (3, H, W) and rgb (H, W, 3), got %s and %s"
                             % (planes.shape, rgb.shape))
    H, W = rgb.shape[:2]
    buf = np.zeros((H, W, POINT_STEP // 4), dtype=np.float32)
    if planes is None:
        buf[..., :3] = xyz
    else:
        buf[..., :3] = np.moveaxis(planes, 0, -1)
    buf[..., 3] = 1.0
    # rgb float = uint32 0x00RRGGBB, little-endian: bytes B, G, R, 0 at offsets 16..19
    buf.view(np.uint8)[..., OFFSET_RGB:OFFSET_RGB + 3] = rgb[..., ::-1]
    return buf.tobytes()


def to_cloud_msg(xyz, rgb, frame_id, stamp=None, planes=None):
    """sensor_msgs/PointCloud2, organized H x W, fields x y z rgb, point_step 32 (openni2 style).

    Pass ``planes`` (3, H, W) instead of ``xyz`` (None) to skip an interleaving copy; ``stamp``
    None leaves the header's zero stamp."""
    from sensor_msgs.msg import PointCloud2, PointField
    H, W = np.asarray(rgb).shape[:2]
    msg = PointCloud2()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.height = H
    msg.width = W
    msg.fields = [PointField(name="x", offset=OFFSET_X, datatype=PointField.FLOAT32, count=1),
                  PointField(name="y", offset=OFFSET_Y, datatype=PointField.FLOAT32, count=1),
                  PointField(name="z", offset=OFFSET_Z, datatype=PointField.FLOAT32, count=1),
                  PointField(name="rgb", offset=OFFSET_RGB, datatype=PointField.FLOAT32, count=1)]
    msg.is_bigendian = False
    msg.point_step = POINT_STEP
    msg.row_step = POINT_STEP * W
    msg.is_dense = False
    msg.data = pack_points(xyz, rgb, planes)
    return msg


def from_cloud_msg(msg):
    """Inverse of ``to_cloud_msg`` for any PointCloud2 with float32 x, y, z, rgb fields.

    Returns (xyz float32 (H, W, 3), rgb uint8 (H, W, 3)).
    """
    offsets = {f.name: f.offset for f in msg.fields}
    for name in ("x", "y", "z", "rgb"):
        if name not in offsets:
            raise ValueError("PointCloud2 has no field %r (fields: %s)" % (name, sorted(offsets)))
    if msg.is_bigendian:
        raise ValueError("big-endian PointCloud2 is not supported")
    H, W, step = msg.height, msg.width, msg.point_step
    raw = np.frombuffer(bytes(msg.data) if not isinstance(msg.data, bytes) else msg.data,
                        dtype=np.uint8)
    if raw.size != H * msg.row_step or msg.row_step != W * step:
        raise ValueError("PointCloud2 data size %d does not match %dx%d, row_step %d"
                         % (raw.size, H, W, msg.row_step))
    rec = raw.reshape(H, W, step)

    def field(name, dtype):
        o = offsets[name]
        return np.ascontiguousarray(rec[..., o:o + 4]).view(dtype)[..., 0]

    xyz = np.stack([field("x", np.float32), field("y", np.float32), field("z", np.float32)],
                   axis=-1)
    packed = field("rgb", np.uint32)
    rgb = np.stack([(packed >> 16) & 0xFF, (packed >> 8) & 0xFF, packed & 0xFF],
                   axis=-1).astype(np.uint8)
    return xyz, rgb
