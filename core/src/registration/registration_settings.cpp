// RegistrationSettings::validate and the names of the registration enums.
#include <cmath>
#include <sstream>
#include <string>

#include "tilam/core/registration/registration.h"

namespace tilam {
namespace {

template <class E, std::size_t N>
Status parseEnum(std::string_view text, const E (&values)[N], const char* what, E& out) {
  std::string accepted;
  for (const E v : values) {
    if (text == toString(v)) {
      out = v;
      return Status::ok();
    }
    accepted += (accepted.empty() ? "" : ", ") + std::string(toString(v));
  }
  return Error(std::string("unknown ") + what + " '" + std::string(text) + "' (expected one of: " + accepted + ")");
}

std::string fieldError(const char* field, double value, const char* expected) {
  std::ostringstream s;
  s << "registration settings: " << field << " = " << value << ", expected " << expected;
  return s.str();
}

}  // namespace

const char* toString(RegistrationMetric metric) {
  switch (metric) {
    case RegistrationMetric::PointToPoint:
      return "p2p";
    case RegistrationMetric::PointToPlane:
      return "p2plane";
    case RegistrationMetric::Gicp:
      return "gicp";
  }
  return "?";
}

const char* toString(RobustKernel kernel) {
  switch (kernel) {
    case RobustKernel::None:
      return "none";
    case RobustKernel::Huber:
      return "huber";
    case RobustKernel::Cauchy:
      return "cauchy";
  }
  return "?";
}

const char* toString(NeighborSearch search) {
  switch (search) {
    case NeighborSearch::KdTree:
      return "kdtree";
    case NeighborSearch::CachedKdTree:
      return "cached-kdtree";
  }
  return "?";
}

const char* toString(Optimizer optimizer) {
  switch (optimizer) {
    case Optimizer::GaussNewton:
      return "gn";
    case Optimizer::LevenbergMarquardt:
      return "lm";
  }
  return "?";
}

Status fromString(std::string_view text, RegistrationMetric& out) {
  constexpr RegistrationMetric values[] = {RegistrationMetric::PointToPoint, RegistrationMetric::PointToPlane,
                                           RegistrationMetric::Gicp};
  return parseEnum(text, values, "registration metric", out);
}

Status fromString(std::string_view text, RobustKernel& out) {
  constexpr RobustKernel values[] = {RobustKernel::None, RobustKernel::Huber, RobustKernel::Cauchy};
  return parseEnum(text, values, "robust kernel", out);
}

Status fromString(std::string_view text, NeighborSearch& out) {
  constexpr NeighborSearch values[] = {NeighborSearch::KdTree, NeighborSearch::CachedKdTree};
  return parseEnum(text, values, "neighbour search", out);
}

Status fromString(std::string_view text, Optimizer& out) {
  constexpr Optimizer values[] = {Optimizer::GaussNewton, Optimizer::LevenbergMarquardt};
  return parseEnum(text, values, "optimizer", out);
}

Status RegistrationSettings::validate() const {
  const auto finite_at_least = [](double v, double lo) { return std::isfinite(v) && v >= lo; };
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!finite_at_least(voxel_size_m, 0.0)) return Error(fieldError("voxel_size_m", voxel_size_m, ">= 0"));
  if (!finite_at_least(coarse_voxel_size_m, 0.0))
    return Error(fieldError("coarse_voxel_size_m", coarse_voxel_size_m, ">= 0"));
  if (coarse_voxel_size_m > 0.0 && coarse_voxel_size_m <= voxel_size_m)
    return Error(fieldError("coarse_voxel_size_m", coarse_voxel_size_m, "0 (off) or > voxel_size_m"));
  if (num_neighbors < 3 || num_neighbors > 128)
    return Error(fieldError("num_neighbors", num_neighbors, "an integer in [3, 128]"));
  if (!(plane_epsilon > 0.0 && plane_epsilon <= 1.0))
    return Error(fieldError("plane_epsilon", plane_epsilon, "in (0, 1]"));
  if (!positive(max_correspondence_m)) return Error(fieldError("max_correspondence_m", max_correspondence_m, "> 0"));
  if (coarse_voxel_size_m > 0.0 && !positive(coarse_max_correspondence_m))
    return Error(fieldError("coarse_max_correspondence_m", coarse_max_correspondence_m, "> 0"));
  if (kernel != RobustKernel::None && !positive(kernel_scale_m))
    return Error(fieldError("kernel_scale_m", kernel_scale_m, "> 0"));
  if (kernel != RobustKernel::None && coarse_voxel_size_m > 0.0 && !positive(coarse_kernel_scale_m))
    return Error(fieldError("coarse_kernel_scale_m", coarse_kernel_scale_m, "> 0"));
  if (max_iterations < 1) return Error(fieldError("max_iterations", max_iterations, ">= 1"));
  if (!positive(translation_tolerance_m))
    return Error(fieldError("translation_tolerance_m", translation_tolerance_m, "> 0"));
  if (!positive(rotation_tolerance_rad))
    return Error(fieldError("rotation_tolerance_rad", rotation_tolerance_rad, "> 0"));
  if (num_threads < 0) return Error(fieldError("num_threads", num_threads, ">= 0 (0 = all cores)"));
  if (!(min_inlier_ratio >= 0.0 && min_inlier_ratio <= 1.0))
    return Error(fieldError("min_inlier_ratio", min_inlier_ratio, "in [0, 1]"));
  if (!(max_rms_m > 0.0)) return Error(fieldError("max_rms_m", max_rms_m, "> 0 (inf allowed)"));
  if (!(min_information_ratio >= 0.0 && min_information_ratio < 1.0))
    return Error(fieldError("min_information_ratio", min_information_ratio, "in [0, 1)"));
  return Status::ok();
}

}  // namespace tilam
