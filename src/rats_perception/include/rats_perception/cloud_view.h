// A non-owning, strided view on a point cloud buffer (an (N, 6) float array or the packed
// XYZRGB layout of a sensor_msgs/PointCloud2), so the detector reads the message data in place.
// ROS-free and PCL-free: the bindings include only this header and detection.h / line_fit.h.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace rats_perception
{

struct CloudView
{
  const std::uint8_t* data = nullptr;  // first point
  std::size_t rows = 0;                // organized clouds: height; unorganized: 1 or N
  std::size_t cols = 0;
  std::ptrdiff_t row_stride = 0;                   // bytes between rows
  std::ptrdiff_t col_stride = 0;                   // bytes between points of a row
  std::size_t off_x = 0, off_y = 4, off_z = 8;     // byte offsets of float32 x, y, z in a point
  bool packed_rgb = true;                          // true: one float32 holding 0x00RRGGBB (openni2)
  std::size_t off_rgb = 16;                        // packed: offset of the rgb float
  std::size_t off_r = 12, off_g = 16, off_b = 20;  // !packed: float32 channels, 0..255

  std::size_t size() const { return rows * cols; }

  const std::uint8_t* point(std::size_t i) const
  {
    const std::size_t r = i / cols, c = i % cols;
    return data + static_cast<std::ptrdiff_t>(r) * row_stride + static_cast<std::ptrdiff_t>(c) * col_stride;
  }

  // Calls f(i, p) for every point in order (i = index, p = its first byte): the batch loops'
  // way through the buffer, without the two integer divisions of point(i).
  template <class F>
  void forEach(F&& f) const
  {
    const std::size_t n_rows = rows, n_cols = cols;
    const std::ptrdiff_t rs = row_stride, cs = col_stride;
    std::size_t i = 0;
    for (std::size_t r = 0; r < n_rows; ++r)
    {
      const std::uint8_t* p = data + static_cast<std::ptrdiff_t>(r) * rs;
      for (std::size_t c = 0; c < n_cols; ++c, ++i, p += cs)
        f(i, p);
    }
  }

  static float readFloat(const std::uint8_t* p)
  {
    float f;
    std::memcpy(&f, p, sizeof f);
    return f;
  }

  void xyzAt(const std::uint8_t* p, float& x, float& y, float& z) const
  {
    x = readFloat(p + off_x);
    y = readFloat(p + off_y);
    z = readFloat(p + off_z);
  }

  void xyz(std::size_t i, float& x, float& y, float& z) const { xyzAt(point(i), x, y, z); }

  // Colour channels 0..255.
  void rgbAt(const std::uint8_t* p, float& r, float& g, float& b) const
  {
    if (packed_rgb)
    {
      std::uint32_t v;
      std::memcpy(&v, p + off_rgb, sizeof v);
      r = static_cast<float>((v >> 16) & 0xffu);
      g = static_cast<float>((v >> 8) & 0xffu);
      b = static_cast<float>(v & 0xffu);
    }
    else
    {
      r = readFloat(p + off_r);
      g = readFloat(p + off_g);
      b = readFloat(p + off_b);
    }
  }

  void rgb(std::size_t i, float& r, float& g, float& b) const { rgbAt(point(i), r, g, b); }
};

// HSV exactly as PCL's PointXYZRGBtoXYZHSV: h in degrees [0, 360), s and v in [0, 1].
inline void rgbToHsv(float r, float g, float b, float& h, float& s, float& v)
{
  const float mx = r > g ? (r > b ? r : b) : (g > b ? g : b);
  const float mn = r < g ? (r < b ? r : b) : (g < b ? g : b);
  v = mx / 255.0f;
  if (mx <= 0.0f)
  {
    h = 0.0f;
    s = 0.0f;
    return;
  }
  const float d = mx - mn;
  s = d / mx;
  if (d <= 0.0f)
  {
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
  if (h < 0.0f)
    h += 360.0f;
}

// An HSV box; h_min > h_max wraps through 0 degrees (reds and pinks).
struct HsvRange
{
  float h_min = 0, s_min = 0, v_min = 0;
  float h_max = 360, s_max = 1, v_max = 1;

  bool contains(float h, float s, float v) const
  {
    if (s < s_min || s > s_max || v < v_min || v > v_max)
      return false;
    if (h_min <= h_max)
      return h >= h_min && h <= h_max;
    return h >= h_min || h <= h_max;
  }
};

// HsvRange::contains(rgbToHsv(r, g, b)) for one range and many pixels, with the same answer for
// every colour; a colour clearly below s_min or v_min (the floor and the walls: nearly every
// pixel) is rejected from its max and min channel, without a division or a branch on the channel
// order. The margin (1e-5 relative) lies far above float rounding, so only clear cases take the
// shortcut; a NaN channel takes the exact path.
class HsvFilter
{
public:
  explicit HsvFilter(const HsvRange& range)
    : range_(range), mx_min_(range.v_min * 255.0f * kMargin), s_min_(range.s_min * kMargin)
  {
  }

  bool operator()(float r, float g, float b) const
  {
    const float mx = std::max(r, std::max(g, b)), mn = std::min(r, std::min(g, b));
    if (!std::isnan(r + g + b) && (mx < mx_min_ || mx - mn < s_min_ * mx))
      return false;
    float h, s, v;
    rgbToHsv(r, g, b, h, s, v);
    return range_.contains(h, s, v);
  }

private:
  static constexpr float kMargin = 1.0f - 1e-5f;
  HsvRange range_;
  float mx_min_;  // v = mx / 255 < v_min
  float s_min_;   // s = (mx - mn) / mx < s_min
};

}  // namespace rats_perception
