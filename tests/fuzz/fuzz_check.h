#pragma once
// Shared by the fuzz targets: the contract checks that turn a broken promise of a reader into a crash the
// fuzzer reports (a plain abort, after printing what was broken).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"
#include "tilam/io/cloud_readers.h"

namespace tilam::fuzz {

/// Aborts with `what` when `condition` is false.
inline void require(bool condition, const char* what) {
  if (condition) return;
  std::fprintf(stderr, "fuzz contract broken: %s\n", what);
  std::abort();
}

/// The fuzzer's bytes as the text of a file.
inline std::string_view bytesOf(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// Every error names its input: the message starts with the source name the reader was given.
inline void requireNamedError(const Error& error, std::string_view source) {
  require(error.message().rfind(source, 0) == 0, "the error message does not start with the source name");
}

/// An Error must name the source; a value must satisfy `check`.
template <class T, class Check>
void requireContract(const Result<T>& result, std::string_view source, const Check& check) {
  if (!result) {
    requireNamedError(result.error(), source);
    return;
  }
  check(result.value());
}

/// What readPointCloud promises of a cloud it returns.
inline void requireLoadedCloud(const LoadedCloud& loaded, const CloudReadOptions& options) {
  require(static_cast<bool>(loaded.cloud.validate()), "the returned cloud fails PointCloud::validate()");
  require(!loaded.cloud.empty(), "an empty cloud was returned instead of the \"no points\" error");
  require(loaded.num_records >= loaded.cloud.size() + loaded.num_skipped_non_finite + loaded.num_skipped_range,
          "more points kept and skipped than records in the file");
  if (!options.skip_non_finite)
    require(loaded.num_skipped_non_finite == 0, "non-finite points skipped when told not to");
  for (const float v : loaded.cloud.intensity) require(std::isfinite(v), "a non-finite intensity was kept");
}

/// parsePointCloud of `bytes` as `format`, with non-finite points skipped and refused, checked as above.
inline void fuzzCloudReader(const std::uint8_t* data, std::size_t size, CloudFormat format, std::string_view source,
                            CloudReadOptions options = {}) {
  const std::string_view bytes = bytesOf(data, size);
  options.format = format;
  for (const bool skip : {true, false}) {
    options.skip_non_finite = skip;
    const Result<LoadedCloud> loaded = parsePointCloud(bytes, source, format, options);
    requireContract(loaded, source, [&](const LoadedCloud& c) {
      require(c.format == format, "the returned format differs from the requested one");
      requireLoadedCloud(c, options);
    });
  }
}

}  // namespace tilam::fuzz
