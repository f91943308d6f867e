// 3DTK uos .3d scans: parsePointCloud as Uos3d, with and without the range filter.

#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tilam;
  for (const bool filter : {true, false}) {
    CloudReadOptions options;
    options.uos_range_filter = filter;
    fuzz::fuzzCloudReader(data, size, CloudFormat::Uos3d, "fuzz.3d", options);
  }
  return 0;
}
