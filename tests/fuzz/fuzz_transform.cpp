// Transform files (4x4 row-major matrices): parseTransform. A transform that parses is rigid, and its text
// (formatTransform) parses back to the same transform (to rounding: parsing re-orthonormalises the rotation).

#include <algorithm>

#include "fuzz_check.h"
#include "tilam/io/transform_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tilam;
  constexpr std::string_view kSource = "fuzz.txt";
  fuzz::requireContract(parseTransform(fuzz::bytesOf(data, size), kSource), kSource, [](const Eigen::Isometry3d& T) {
    fuzz::require(T.matrix().allFinite(), "the transform has a non-finite entry");
    fuzz::require((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-9,
                  "the rotation is not orthonormal");
    const Result<Eigen::Isometry3d> again = parseTransform(formatTransform(T), "formatted");
    fuzz::require(static_cast<bool>(again), "formatTransform's text does not parse");
    fuzz::require((again->matrix() - T.matrix()).cwiseAbs().maxCoeff() <=
                      1e-12 * std::max(1.0, T.translation().cwiseAbs().maxCoeff()),
                  "formatTransform's text parses to another transform");
  });
  return 0;
}
