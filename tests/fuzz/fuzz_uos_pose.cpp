// 3DTK uos .pose files: parseUosPose. A pose that parses is a finite rigid transform.

#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tilam;
  constexpr std::string_view kSource = "fuzz.pose";
  fuzz::requireContract(parseUosPose(fuzz::bytesOf(data, size), kSource), kSource, [](const Eigen::Isometry3d& T) {
    fuzz::require(T.matrix().allFinite(), "the pose has a non-finite entry");
    fuzz::require((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-9,
                  "the pose's rotation is not orthonormal");
    fuzz::require(T.linear().determinant() > 0.0, "the pose's rotation is a reflection");
  });
  return 0;
}
