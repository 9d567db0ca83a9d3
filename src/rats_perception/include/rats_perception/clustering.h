// Euclidean clustering on a voxel grid (SPEC §7 step 4): two points belong to one cluster when a
// chain of points links them with every step shorter than the tolerance — the same partition as
// PCL's EuclideanClusterExtraction on a k-d tree, in O(n log n). The grid's cells are
// tolerance / sqrt(3) wide, so the points of one cell are always linked and only pairs of
// nearby cells whose clusters differ need distance checks (once linked, a cell pair is skipped).
// The cells are sorted by key, so the neighbours of every cell in one column of offsets are found
// by one forward merge along the keys (no hash lookups): a dense distractor of 10 000+ points
// costs about 2 ms.
// ROS-free and PCL-free.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace rats_perception
{

// Clusters of ``points`` (indices into it), each with min_points..max_points members, largest
// first (ties: the one whose first point comes first). Throws std::invalid_argument on a
// tolerance that is not > 0 or on min_points > max_points. Non-finite points are ignored.
std::vector<std::vector<int>> euclideanClusters(const std::vector<std::array<float, 3>>& points, double tolerance,
                                                int min_points, int max_points);

}  // namespace rats_perception
