// PLY: parsePointCloud as Ply (ascii, binary_little_endian, binary_big_endian; the vertex element).

#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tilam::fuzz::fuzzCloudReader(data, size, tilam::CloudFormat::Ply, "fuzz.ply");
  return 0;
}
