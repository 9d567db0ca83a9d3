// The grid clustering (clustering.h) against PCL's k-d tree EuclideanClusterExtraction: the same
// partition on random and structured clouds, chains, exact tolerances, NaNs and bad parameters.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include "rats_perception/clustering.h"

using rats_perception::euclideanClusters;
using Points = std::vector<std::array<float, 3>>;

namespace
{

std::set<std::vector<int>> asSet(std::vector<std::vector<int>> clusters)
{
  std::set<std::vector<int>> out;
  for (auto& c : clusters)
  {
    std::sort(c.begin(), c.end());
    out.insert(c);
  }
  return out;
}

std::vector<std::vector<int>> pclClusters(const Points& pts, double tol, int min_pts, int max_pts)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : pts)
    cloud->push_back(pcl::PointXYZ(p[0], p[1], p[2]));
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  tree->setInputCloud(cloud);
  std::vector<pcl::PointIndices> idx;
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(tol);
  ec.setMinClusterSize(min_pts);
  ec.setMaxClusterSize(max_pts);
  ec.setSearchMethod(tree);
  ec.setInputCloud(cloud);
  ec.extract(idx);
  std::vector<std::vector<int>> out;
  for (const auto& i : idx)
    out.push_back(i.indices);
  return out;
}

// blobs of points (Gaussian, a few cm) plus uniform clutter, scaled like the wall camera's floor
Points randomScene(unsigned seed, int n_blobs, int per_blob, int clutter)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::normal_distribution<float> g(0.0f, 0.02f);
  Points pts;
  for (int b = 0; b < n_blobs; ++b)
  {
    const float cx = u(rng), cy = u(rng), cz = 2.0f + 0.5f * u(rng);
    for (int i = 0; i < per_blob; ++i)
      pts.push_back({ { cx + g(rng), cy + g(rng), cz + 0.3f * g(rng) } });
  }
  for (int i = 0; i < clutter; ++i)
    pts.push_back({ { u(rng), u(rng), 2.0f + 0.5f * u(rng) } });
  return pts;
}

}  // namespace

TEST(Clustering, SamePartitionAsPclKdTree)
{
  for (unsigned seed = 1; seed <= 12; ++seed)
  {
    const Points pts = randomScene(seed, 6, 150, 400);
    for (double tol : { 0.005, 0.01, 0.02, 0.05 })
    {
      for (int min_pts : { 1, 10 })
      {
        const auto ours = euclideanClusters(pts, tol, min_pts, 1000000);
        const auto ref = pclClusters(pts, tol, min_pts, 1000000);
        EXPECT_EQ(asSet(ours), asSet(ref)) << "seed " << seed << " tol " << tol << " min " << min_pts;
        for (std::size_t i = 1; i < ours.size(); ++i)
          EXPECT_GE(ours[i - 1].size(), ours[i].size());
      }
    }
  }
}

TEST(Clustering, ChainsLinkAndGapsSplit)
{
  Points pts;
  for (int i = 0; i < 100; ++i)
    pts.push_back({ { 0.009f * i, 0.0f, 1.0f } });  // a 0.9 m chain, 9 mm steps
  for (int i = 0; i < 20; ++i)
    pts.push_back({ { 0.0f, 0.5f + 0.011f * i, 1.0f } });  // steps above 1 cm
  const auto c = euclideanClusters(pts, 0.01, 1, 1000000);
  ASSERT_EQ(c.size(), 21u);  // the long chain, then 20 single points
  EXPECT_EQ(c[0].size(), 100u);
  EXPECT_EQ(c[0].front(), 0);
  EXPECT_EQ(c[1].size(), 1u);
  // min / max size
  EXPECT_EQ(euclideanClusters(pts, 0.01, 2, 1000000).size(), 1u);
  EXPECT_EQ(euclideanClusters(pts, 0.01, 1, 99).size(), 20u);
  EXPECT_EQ(euclideanClusters(pts, 0.012, 1, 1000000).size(), 2u);
}

TEST(Clustering, DiagonalNeighboursAcrossCells)
{
  // two points 0.99 tol apart along the space diagonal land in cells two apart: still linked
  const float s = 0.99f * 0.02f / std::sqrt(3.0f);
  Points pts{ { { 0.0001f, 0.0001f, 0.0001f } }, { { 0.0001f + s, 0.0001f + s, 0.0001f + s } } };
  EXPECT_EQ(euclideanClusters(pts, 0.02, 1, 10).size(), 1u);
  const float t = 1.02f * 0.02f / std::sqrt(3.0f);
  Points far{ { { 0.0001f, 0.0001f, 0.0001f } }, { { 0.0001f + t, 0.0001f + t, 0.0001f + t } } };
  EXPECT_EQ(euclideanClusters(far, 0.02, 1, 10).size(), 2u);
}

TEST(Clustering, NansIgnoredAndBadParametersThrow)
{
  const float nan = std::numeric_limits<float>::quiet_NaN();
  Points pts{ { { 0, 0, 1 } }, { { nan, 0, 1 } }, { { 0.001f, 0, 1 } } };
  const auto c = euclideanClusters(pts, 0.01, 1, 10);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0], (std::vector<int>{ 0, 2 }));
  EXPECT_TRUE(euclideanClusters({}, 0.01, 1, 10).empty());
  EXPECT_THROW(euclideanClusters(pts, 0.0, 1, 10), std::invalid_argument);
  EXPECT_THROW(euclideanClusters(pts, -1.0, 1, 10), std::invalid_argument);
  EXPECT_THROW(euclideanClusters(pts, 0.01, 5, 4), std::invalid_argument);
}

TEST(Clustering, DenseSurfaceIsOneCluster)
{
  // a 0.6 x 0.35 m surface sampled every 3 mm (~23 000 points, like a same-colour box near the
  // wall camera) is one cluster, as for the k-d tree (speed: bench/perception_bench.py)
  Points pts;
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 117; ++j)
      pts.push_back({ { 0.003f * i, 0.003f * j, 2.0f + 0.0005f * ((i * 7 + j * 3) % 5) } });
  const auto ours = euclideanClusters(pts, 0.02, 10, 1000000);
  ASSERT_EQ(ours.size(), 1u);
  EXPECT_EQ(asSet(ours), asSet(pclClusters(pts, 0.02, 10, 1000000)));
}
