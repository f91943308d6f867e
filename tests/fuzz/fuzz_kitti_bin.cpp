// KITTI Velodyne .bin: parsePointCloud as KittiBin (float32 x y z reflectance per point).

#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tilam::fuzz::fuzzCloudReader(data, size, tilam::CloudFormat::KittiBin, "fuzz.bin");
  return 0;
}
