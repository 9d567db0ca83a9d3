// Euclidean clustering on a voxel grid; see clustering.h.
#include "rats_perception/clustering.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

namespace rats_perception
{
namespace
{

struct UnionFind
{
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int a)
  {
    while (parent[a] != a)
    {
      parent[a] = parent[parent[a]];  // path halving
      a = parent[a];
    }
    return a;
  }
  void unite(int a, int b)
  {
    a = find(a);
    b = find(b);
    if (a != b)
      parent[std::max(a, b)] = std::min(a, b);
  }
};

// 21 bits per axis: +-1e6 cells (at a 1 mm tolerance, +-0.6 km). Every biased component lies in
// (3, 2^21 - 3), so a neighbour's key is the cell's key plus a constant per offset (no carries).
constexpr std::int64_t kBias = 1 << 20;
std::int64_t cellKey(std::int64_t i, std::int64_t j, std::int64_t k)
{
  return ((i + kBias) << 42) | ((j + kBias) << 21) | (k + kBias);
}
std::int64_t keyOffset(int di, int dj, int dk)
{
  return static_cast<std::int64_t>(di) * (std::int64_t{ 1 } << 42) +
         static_cast<std::int64_t>(dj) * (std::int64_t{ 1 } << 21) + dk;
}

// The points binned into cells of the grid, sorted by cell key: each cell's points are one run
// (in point order), and the cells are in key order, so the neighbours at one offset are found by
// one merge along the sorted keys (no hash lookups: they were most of the cost, one cache miss each).
struct Grid
{
  std::vector<std::pair<std::int64_t, int>> keyed;  // (cell key, point index), sorted
  std::vector<std::int64_t> cell_key;               // sorted
  std::vector<int> cell_begin;                      // cell c's points: keyed[cell_begin[c] .. cell_begin[c + 1])
  std::vector<int> cell_of;                         // the cell of each point; -1: not finite or out of range
  int num_cells = 0;
};

Grid binPoints(const std::vector<std::array<float, 3>>& points, double cell)
{
  Grid g;
  g.keyed.reserve(points.size());
  for (std::size_t p = 0; p < points.size(); ++p)
  {
    const auto& q = points[p];
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2]))
      continue;
    std::int64_t ijk[3];
    bool in_range = true;
    for (int a = 0; a < 3; ++a)
    {
      const double c = std::floor(q[a] / cell);
      in_range = in_range && std::fabs(c) < static_cast<double>(kBias - 3);
      ijk[a] = static_cast<std::int64_t>(c);
    }
    if (in_range)
      g.keyed.emplace_back(cellKey(ijk[0], ijk[1], ijk[2]), static_cast<int>(p));
  }
  std::sort(g.keyed.begin(), g.keyed.end());
  g.cell_of.assign(points.size(), -1);
  for (std::size_t i = 0; i < g.keyed.size(); ++i)
  {
    if (g.cell_key.empty() || g.keyed[i].first != g.cell_key.back())
    {
      g.cell_key.push_back(g.keyed[i].first);
      g.cell_begin.push_back(static_cast<int>(i));
    }
    g.cell_of[g.keyed[i].second] = static_cast<int>(g.cell_key.size()) - 1;
  }
  g.num_cells = static_cast<int>(g.cell_key.size());
  g.cell_begin.push_back(static_cast<int>(g.keyed.size()));
  return g;
}

// Neighbour offsets (di, dj, dk_min..dk_max) of one column of cells.
struct Column
{
  int di, dj, dk_min, dk_max;
};

// The neighbour offsets within two cells whose nearest corners can be closer than the tolerance,
// half of them (each unordered cell pair is visited once; every kept offset's key is > 0),
// grouped by (di, dj): the kept dk of one group are a contiguous range, whose cells' keys are one
// contiguous key range (k is the key's lowest field).
std::vector<Column> neighbourColumns(double cell, double tol2)
{
  std::vector<Column> columns;
  for (int di = 0; di <= 2; ++di)
    for (int dj = -2; dj <= 2; ++dj)
    {
      Column col{ di, dj, 3, -3 };
      for (int dk = -2; dk <= 2; ++dk)
      {
        const std::array<int, 3> d{ { di, dj, dk } };
        if (d <= std::array<int, 3>{ { 0, 0, 0 } })
          continue;
        double gap2 = 0;
        for (int a : d)
          gap2 += std::pow(std::max(std::abs(a) - 1, 0) * cell, 2);
        if (gap2 >= tol2)
          continue;
        col.dk_min = std::min(col.dk_min, dk);
        col.dk_max = std::max(col.dk_max, dk);
      }
      if (col.dk_min <= col.dk_max)
        columns.push_back(col);
    }
  return columns;
}

// Joins the cells of one grid whose points come within the tolerance into sets (a union-find on
// the cells). The bounding box of each cell's points decides most pairs: a cell pair whose boxes
// lie farther apart than the tolerance cannot link, one whose boxes lie within it always links
// (no point checks).
class CellLinker
{
public:
  CellLinker(const std::vector<std::array<float, 3>>& points, const Grid& grid, double tol2)
    : points_(points), grid_(grid), tol2_(tol2), sets_(static_cast<std::size_t>(grid.num_cells))
  {
    boxes_.resize(static_cast<std::size_t>(grid.num_cells));
    for (int c = 0; c < grid.num_cells; ++c)
      boxes_[c] = boxOf(c);
  }

  // Two passes: touching cells first (they link a dense surface into one cluster), then all (the
  // cells two apart, most of which by then share a cluster and cost one comparison).
  void linkAll(const std::vector<Column>& columns)
  {
    for (int pass = 0; pass < 2; ++pass)
      for (const Column& col : columns)
      {
        int k0 = col.dk_min, k1 = col.dk_max;
        if (pass == 0)
        {
          if (std::abs(col.dj) > 1 || col.di > 1)
            continue;
          k0 = std::max(k0, -1);
          k1 = std::min(k1, 1);
          if (k0 > k1)
            continue;
        }
        linkColumn(col, k0, k1);
      }
  }

  // The set (its root cell) of cell c.
  int setOf(int c) { return sets_.find(c); }

private:
  using Box = std::array<float, 6>;  // min x, y, z, max x, y, z

  Box boxOf(int c) const
  {
    Box b{ { std::numeric_limits<float>::max(), std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
             std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest(),
             std::numeric_limits<float>::lowest() } };
    for (int i = grid_.cell_begin[c]; i < grid_.cell_begin[c + 1]; ++i)
      for (int a = 0; a < 3; ++a)
      {
        b[a] = std::min(b[a], points_[grid_.keyed[i].second][a]);
        b[3 + a] = std::max(b[3 + a], points_[grid_.keyed[i].second][a]);
      }
    return b;
  }

  // Per column one merge along the sorted keys: lo is the first cell at or above the column's key
  // range for cell c, and it only moves forward as c does.
  void linkColumn(const Column& col, int k0, int k1)
  {
    const int num_cells = grid_.num_cells;
    const std::vector<std::int64_t>& cell_key = grid_.cell_key;
    const std::int64_t first = keyOffset(col.di, col.dj, k0), last = keyOffset(col.di, col.dj, k1);
    for (int c = 0, lo = 0; c < num_cells && lo < num_cells; ++c)
    {
      const std::int64_t from = cell_key[c] + first, to = cell_key[c] + last;  // increase with c
      while (lo < num_cells && cell_key[lo] < from)
        ++lo;
      for (int n = lo; n < num_cells && cell_key[n] <= to; ++n)
        link(c, n);
    }
  }

  // The squared gap between the boxes of cells c and n (near2) and the squared diagonal of the
  // box around both (far2).
  void boxGaps(int c, int n, double& near2, double& far2) const
  {
    const Box &bc = boxes_[c], &bn = boxes_[n];
    near2 = far2 = 0;
    for (int a = 0; a < 3; ++a)
    {
      const double lo = std::max(bc[a], bn[a]), hi = std::min(bc[3 + a], bn[3 + a]);
      const double gap = std::max(0.0, lo - hi);  // between the boxes along a
      const double span = std::max(bc[3 + a], bn[3 + a]) - std::min(bc[a], bn[a]);
      near2 += gap * gap;
      far2 += span * span;
    }
  }

  void link(int c, int n)
  {
    if (sets_.find(c) == sets_.find(n))
      return;
    double near2, far2;
    boxGaps(c, n, near2, far2);
    if (near2 > tol2_)
      return;
    if (far2 <= tol2_ || anyPairWithin(c, n))
      sets_.unite(c, n);
  }

  // Whether some point of cell c lies within the tolerance of some point of cell n.
  bool anyPairWithin(int c, int n) const
  {
    for (int i = grid_.cell_begin[c]; i < grid_.cell_begin[c + 1]; ++i)
    {
      const auto& a = points_[grid_.keyed[i].second];
      for (int j = grid_.cell_begin[n]; j < grid_.cell_begin[n + 1]; ++j)
      {
        const auto& b = points_[grid_.keyed[j].second];
        const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
        if (dx * dx + dy * dy + dz * dz <= tol2_)
          return true;
      }
    }
    return false;
  }

  const std::vector<std::array<float, 3>>& points_;
  const Grid& grid_;
  const double tol2_;
  std::vector<Box> boxes_;
  UnionFind sets_;
};

// The clusters in point order (each one's indices come out sorted), those with min_points ..
// max_points members, largest first (ties: the one whose first point comes first).
std::vector<std::vector<int>> collectClusters(const Grid& grid, CellLinker& linker, int min_points, int max_points)
{
  std::vector<int> cluster_of_root(static_cast<std::size_t>(grid.num_cells), -1);
  std::vector<std::vector<int>> by_root;
  for (std::size_t p = 0; p < grid.cell_of.size(); ++p)
  {
    if (grid.cell_of[p] < 0)
      continue;
    int& k = cluster_of_root[linker.setOf(grid.cell_of[p])];
    if (k < 0)
    {
      k = static_cast<int>(by_root.size());
      by_root.emplace_back();
    }
    by_root[k].push_back(static_cast<int>(p));
  }
  std::vector<std::vector<int>> clusters;
  for (auto& members : by_root)
  {
    const auto n = static_cast<long long>(members.size());
    if (n < min_points || n > max_points)
      continue;
    clusters.push_back(std::move(members));
  }
  std::sort(clusters.begin(), clusters.end(), [](const std::vector<int>& a, const std::vector<int>& b) {
    return a.size() != b.size() ? a.size() > b.size() : a.front() < b.front();
  });
  return clusters;
}

}  // namespace

std::vector<std::vector<int>> euclideanClusters(const std::vector<std::array<float, 3>>& points, double tolerance,
                                                int min_points, int max_points)
{
  if (!(tolerance > 0) || !std::isfinite(tolerance))
    throw std::invalid_argument("cluster tolerance must be > 0 m, got " + std::to_string(tolerance));
  if (min_points > max_points)
    throw std::invalid_argument("min_points must not exceed max_points");
  const double cell = tolerance / std::sqrt(3.0);
  const double tol2 = tolerance * tolerance;
  const Grid grid = binPoints(points, cell);
  CellLinker linker(points, grid, tol2);
  linker.linkAll(neighbourColumns(cell, tol2));
  return collectClusters(grid, linker, min_points, max_points);
}

}  // namespace rats_perception
