// A non-owning, strided view on a point cloud buffer (an (N, 6) float array or the packed
// XYZRGB layout of a sensor_msgs/PointCloud2), so the detector reads the message data in place.
// ROS-free and PCL-free: the bindings include only this header and detection.h / line_fit.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace rats_perception {

struct CloudView {
  const std::uint8_t* data = nullptr;  // first point
  std::size_t rows = 0;                // organized clouds: height; unorganized: 1 or N
  std::size_t cols = 0;
  std::ptrdiff_t row_stride = 0;       // bytes between rows
  std::ptrdiff_t col_stride = 0;       // bytes between points of a row
  std::size_t off_x = 0, off_y = 4, off_z = 8;  // byte offsets of float32 x, y, z in a point
  bool packed_rgb = true;              // true: one float32 holding 0x00RRGGBB (openni2)
  std::size_t off_rgb = 16;            // packed: offset of the rgb float
  std::size_t off_r = 12, off_g = 16, off_b = 20;  // !packed: float32 channels, 0..255

  std::size_t size() const { return rows * cols; }

  const std::uint8_t* point(std::size_t i) const {
    const std::size_t r = i / cols, c = i % cols;
    return data + static_cast<std::ptrdiff_t>(r) * row_stride + static_cast<std::ptrdiff_t>(c) * col_stride;
  }

  static float readFloat(const std::uint8_t* p) {
    float f;
    std::memcpy(&f, p, sizeof f);
    return f;
  }

  void xyz(std::size_t i, float& x, float& y, float& z) const {
    const std::uint8_t* p = point(i);
    x = readFloat(p + off_x);
    y = readFloat(p + off_y);
    z = readFloat(p + off_z);
  }

  // Colour channels 0..255.
  void rgb(std::size_t i, float& r, float& g, float& b) const {
    const std::uint8_t* p = point(i);
    if (packed_rgb) {
      std::uint32_t v;
      std::memcpy(&v, p + off_rgb, sizeof v);
      r = static_cast<float>((v >> 16) & 0xffu);
      g = static_cast<float>((v >> 8) & 0xffu);
      b = static_cast<float>(v & 0xffu);
    } else {
      r = readFloat(p + off_r);
      g = readFloat(p + off_g);
      b = readFloat(p + off_b);
    }
  }
};

// HSV exactly as PCL's PointXYZRGBtoXYZHSV: h in degrees [0, 360), s and v in [0, 1].
inline void rgbToHsv(float r, float g, float b, float& h, float& s, float& v) {
  const float mx = r > g ? (r > b ? r : b) : (g > b ? g : b);
  const float mn = r < g ? (r < b ? r : b) : (g < b ? g : b);
  v = mx / 255.0f;
  if (mx <= 0.0f) {
    h = 0.0f;
    s = 0.0f;
    return;
  }
  const float d = mx - mn;
  s = d / mx;
  if (d <= 0.0f) {
    h = 0.0f;
    return;
  }
  if (r == mx)
    h = (g - b) / d;
  else if (g == mx)
    h = 2.0f + (b - r) / d;
  else
    h = 4.0f + (r - g) / d;
  h *= 60.0f;
  if (h < 0.0f) h += 360.0f;
}

// An HSV box; h_min > h_max wraps through 0 degrees (reds and pinks).
struct HsvRange {
  float h_min = 0, s_min = 0, v_min = 0;
  float h_max = 360, s_max = 1, v_max = 1;

  bool contains(float h, float s, float v) const {
    if (s < s_min || s > s_max || v < v_min || v > v_max) return false;
    if (h_min <= h_max) return h >= h_min && h <= h_max;
    return h >= h_min || h <= h_max;
  }
};

}  // namespace rats_perception
