#pragma once
// Fixtures for the io tests that use PCL as the oracle of our codecs.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <random>

namespace tilam::test {

/// n points with coordinates uniform in [-coordinate_m, coordinate_m] and intensity in [0, intensity_max].
inline pcl::PointCloud<pcl::PointXYZI> randomPclCloud(unsigned seed, std::size_t n, float coordinate_m,
                                                      float intensity_max) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coordinate(-coordinate_m, coordinate_m), intensity(0.0f, intensity_max);
  pcl::PointCloud<pcl::PointXYZI> cloud;
  for (std::size_t i = 0; i < n; ++i) {
    pcl::PointXYZI p;
    p.x = coordinate(rng);
    p.y = coordinate(rng);
    p.z = coordinate(rng);
    p.intensity = intensity(rng);
    cloud.push_back(p);
  }
  return cloud;
}

}  // namespace tilam::test
