#pragma once
// Internal file-system helpers of io/ (POSIX). Not part of the public API.

#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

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

/// Moves the finished directory `temp` to `dir`. With `replace`, an existing `dir` is exchanged atomically
/// (renameat2 RENAME_EXCHANGE; where the file system lacks it, the old one is moved aside first and put back
/// on failure) and then removed: readers see the old or the new directory, never none or a partial one.
[[nodiscard]] Status installDirectory(const std::filesystem::path& temp, const std::filesystem::path& dir,
                                      bool replace);

/// Removes a directory tree when it goes out of scope, unless released (temp directories on error paths).
class TreeRemover {
 public:
  explicit TreeRemover(std::filesystem::path path) : path_(std::move(path)) {}
  TreeRemover(const TreeRemover&) = delete;
  TreeRemover& operator=(const TreeRemover&) = delete;
  ~TreeRemover() {
    if (path_.empty()) return;
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  void release() { path_.clear(); }

 private:
  std::filesystem::path path_;
};

}  // namespace tilam::io_detail
