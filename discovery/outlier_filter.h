#pragma once
// Statistical outlier removal for the object models (the global step's last filter), without a
// k-d tree: the same answer as pcl::StatisticalOutlierRemoval, found on a grid of cells.
//
// PCL's filter asks a k-d tree for the k nearest neighbours of every point, one point at a time;
// on the object models that search was about half of the global step's time (BENCHMARKS.md,
// session 28). A model's points lie on a voxel lattice, so their neighbours are a cell or two
// away: the search here looks at cubes of cells around each point, one ring wider at a time
// (skipping the rows of cells beyond the k-th nearest seen), until no unseen point can be nearer
// than it. The distances are the k-d tree's (the same float arithmetic), and the mean, deviation
// and threshold are computed as PCL computes them, so the same points are kept.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace lrod::discovery {

// The indices (ascending) of the points of `points` that pcl::StatisticalOutlierRemoval with
// setMeanK(neighbours) and setStddevMulThresh(stddev_mul) keeps: a point goes when the mean
// distance to its `neighbours` nearest others exceeds the mean of those means by more than
// stddev_mul standard deviations. `cell_size` (metres, > 0) only sets the speed: about 1.5
// times the points' spacing. Every point is kept when there are no more points than
// `neighbours` or neighbours < 1. Points must be finite.
std::vector<uint32_t> StatisticalInliers(std::span<const Eigen::Vector3f> points, int neighbours,
                                         double stddev_mul, float cell_size);

}  // namespace lrod::discovery
