// CSV/XYZ text: parsePointCloud as Csv (comma or whitespace separated, with or without a header line).

#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tilam::fuzz::fuzzCloudReader(data, size, tilam::CloudFormat::Csv, "fuzz.csv");
  return 0;
}
