// PCD: the session-scan reader (parseScanPcd) and the third-party cloud reader (parsePointCloud as Pcd) on the
// same bytes; ascii, binary and binary_compressed data.

#include "fuzz_check.h"
#include "tilam/io/pcd.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tilam;
  constexpr std::string_view kSource = "fuzz.pcd";
  const std::string_view bytes = fuzz::bytesOf(data, size);

  fuzz::requireContract(
      parseScanPcd(bytes, kSource, ScanAngleConvention::PaperEquations), kSource, [](const Scan& scan) {
        fuzz::require(static_cast<bool>(scan.cloud_L.validate()), "the scan's cloud fails PointCloud::validate()");
        fuzz::require(scan.raw.measurements.empty() || scan.raw.measurements.size() == scan.cloud_L.size(),
                      "raw measurements and points differ in number");
      });
  fuzz::fuzzCloudReader(data, size, CloudFormat::Pcd, kSource);
  return 0;
}
