#pragma once
// Internal file-system helpers of io/ (POSIX). Not part of the public API.

#include <filesystem>
#include <string>
#include <string_view>

#include "tilam/core/result.h"

namespace tilam::io_detail {

/// The text of an errno value, e.g. "No such file or directory".
std::string osError(int errnum);

/// Creates a new, empty file `dir/<prefix><random><suffix>` (O_EXCL, mode 0666 before the umask).
Result<std::filesystem::path> createUniqueFile(const std::filesystem::path& dir, std::string_view prefix,
                                               std::string_view suffix);

/// Creates a new, empty directory `<base><random>` (mode 0777 before the umask) next to `base`.
Result<std::filesystem::path> createUniqueDirectory(const std::string& base);

/// fsyncs a directory so that renames and new entries in it are durable.
[[nodiscard]] Status syncDirectory(const std::filesystem::path& dir);

}  // namespace tilam::io_detail
