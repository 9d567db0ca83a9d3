// Euclidean clustering on a voxel grid; see clustering.h.
#include "rats_perception/clustering.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>

namespace rats_perception {
namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int a) {
    while (parent[a] != a) {
      parent[a] = parent[parent[a]];  // path halving
      a = parent[a];
    }
    return a;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// 21 bits per axis: +-1e6 cells (at a 1 mm tolerance, +-0.6 km)
constexpr std::int64_t kBias = 1 << 20;
std::int64_t cellKey(std::int64_t i, std::int64_t j, std::int64_t k) {
  return ((i + kBias) << 42) | ((j + kBias) << 21) | (k + kBias);
}

// Open-addressing hash map cell key -> cell index (linear probing, power-of-two capacity): the
// neighbour lookups are most of the work, and std::unordered_map's nodes cost a cache miss each.
class CellTable {
 public:
  explicit CellTable(std::size_t n) {
    std::size_t cap = 16;
    while (cap < 2 * n + 1) cap <<= 1;
    keys_.assign(cap, kEmpty);
    values_.assign(cap, -1);
    mask_ = cap - 1;
  }
  // the index stored for key, or -1
  int find(std::int64_t key) const {
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return values_[i];
      if (keys_[i] == kEmpty) return -1;
    }
  }
  // (index, inserted): the stored index, or value if the key was new
  std::pair<int, bool> insert(std::int64_t key, int value) {
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return {values_[i], false};
      if (keys_[i] == kEmpty) {
        keys_[i] = key;
        values_[i] = value;
        return {value, true};
      }
    }
  }

 private:
  static constexpr std::int64_t kEmpty = -1;  // cellKey() is never negative
  std::size_t slot(std::int64_t key) const {
    return static_cast<std::size_t>((static_cast<std::uint64_t>(key) * 0x9E3779B97F4A7C15ull) >> 20) & mask_;
  }
  std::vector<std::int64_t> keys_;
  std::vector<int> values_;
  std::size_t mask_ = 0;
};

}  // namespace

std::vector<std::vector<int>> euclideanClusters(const std::vector<std::array<float, 3>>& points,
                                                double tolerance, int min_points, int max_points) {
  if (!(tolerance > 0) || !std::isfinite(tolerance))
    throw std::invalid_argument("cluster tolerance must be > 0 m, got " + std::to_string(tolerance));
  if (min_points > max_points) throw std::invalid_argument("min_points must not exceed max_points");
  const double cell = tolerance / std::sqrt(3.0);
  const double tol2 = tolerance * tolerance;

  // points -> cells (the points of one cell lie within its diagonal = tolerance of each other)
  CellTable cell_index(points.size());
  std::vector<std::array<std::int64_t, 3>> cell_ijk;
  std::vector<std::vector<int>> cell_points;
  for (std::size_t p = 0; p < points.size(); ++p) {
    const auto& q = points[p];
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) continue;
    std::array<std::int64_t, 3> ijk;
    bool in_range = true;
    for (int a = 0; a < 3; ++a) {
      const double c = std::floor(q[a] / cell);
      in_range = in_range && std::fabs(c) < static_cast<double>(kBias - 3);
      ijk[a] = static_cast<std::int64_t>(c);
    }
    if (!in_range) continue;
    const auto ins = cell_index.insert(cellKey(ijk[0], ijk[1], ijk[2]), static_cast<int>(cell_ijk.size()));
    if (ins.second) {
      cell_ijk.push_back(ijk);
      cell_points.emplace_back();
    }
    cell_points[ins.first].push_back(static_cast<int>(p));
  }

  // neighbour offsets within two cells whose nearest corners can be closer than the tolerance,
  // half of them (each unordered cell pair is visited once)
  std::vector<std::array<int, 3>> offsets;
  for (int di = -2; di <= 2; ++di)
    for (int dj = -2; dj <= 2; ++dj)
      for (int dk = -2; dk <= 2; ++dk) {
        const std::array<int, 3> d{{di, dj, dk}};
        if (d < std::array<int, 3>{{0, 0, 0}} || (di == 0 && dj == 0 && dk == 0)) continue;
        double gap2 = 0;
        for (int a : d) gap2 += std::pow(std::max(std::abs(a) - 1, 0) * cell, 2);
        if (gap2 < tol2) offsets.push_back(d);
      }

  // the bounding box of each cell's points: a cell pair whose boxes lie farther apart than the
  // tolerance cannot link, one whose boxes lie within it always links (no point checks)
  std::vector<std::array<float, 6>> box(cell_ijk.size());
  for (std::size_t c = 0; c < cell_ijk.size(); ++c) {
    std::array<float, 6> b{{std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                            std::numeric_limits<float>::max(), std::numeric_limits<float>::lowest(),
                            std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest()}};
    for (int p : cell_points[c])
      for (int a = 0; a < 3; ++a) {
        b[a] = std::min(b[a], points[p][a]);
        b[3 + a] = std::max(b[3 + a], points[p][a]);
      }
    box[c] = b;
  }
  auto box_gaps = [&](int c, int n, double& near2, double& far2) {
    near2 = far2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double lo = std::max(box[c][a], box[n][a]), hi = std::min(box[c][3 + a], box[n][3 + a]);
      const double gap = std::max(0.0, lo - hi);  // between the boxes along a
      const double span = std::max(box[c][3 + a], box[n][3 + a]) - std::min(box[c][a], box[n][a]);
      near2 += gap * gap;
      far2 += span * span;
    }
  };

  UnionFind uf(cell_ijk.size());
  auto link = [&](int c, int n) {
    if (uf.find(c) == uf.find(n)) return;
    double near2, far2;
    box_gaps(c, n, near2, far2);
    if (near2 > tol2) return;
    bool linked = far2 <= tol2;
    for (std::size_t i = 0; !linked && i < cell_points[c].size(); ++i) {
      const auto& a = points[cell_points[c][i]];
      for (int q : cell_points[n]) {
        const auto& b = points[q];
        const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
        if (dx * dx + dy * dy + dz * dz <= tol2) {
          linked = true;
          break;
        }
      }
    }
    if (linked) uf.unite(c, n);
  };
  // two passes: touching cells first (they link a dense surface into one cluster), then the
  // cells two apart, most of which by then share a cluster and cost one lookup
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t c = 0; c < cell_ijk.size(); ++c) {
      const auto& ijk = cell_ijk[c];
      for (const auto& d : offsets) {
        const bool touching = std::abs(d[0]) <= 1 && std::abs(d[1]) <= 1 && std::abs(d[2]) <= 1;
        if (touching != (pass == 0)) continue;
        const int n = cell_index.find(cellKey(ijk[0] + d[0], ijk[1] + d[1], ijk[2] + d[2]));
        if (n >= 0) link(static_cast<int>(c), n);
      }
    }

  std::unordered_map<int, std::vector<int>> by_root;
  for (std::size_t c = 0; c < cell_ijk.size(); ++c) {
    auto& members = by_root[uf.find(static_cast<int>(c))];
    members.insert(members.end(), cell_points[c].begin(), cell_points[c].end());
  }
  std::vector<std::vector<int>> clusters;
  for (auto& kv : by_root) {
    const auto n = static_cast<long long>(kv.second.size());
    if (n < min_points || n > max_points) continue;
    std::sort(kv.second.begin(), kv.second.end());
    clusters.push_back(std::move(kv.second));
  }
  std::sort(clusters.begin(), clusters.end(), [](const std::vector<int>& a, const std::vector<int>& b) {
    return a.size() != b.size() ? a.size() > b.size() : a.front() < b.front();
  });
  return clusters;
}

}  // namespace rats_perception
