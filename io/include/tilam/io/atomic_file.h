#pragma once
// Whole-file reads and atomic writes (docs/architecture.md §Errors: writes are temp file + rename).
//
// An atomic write creates a uniquely named temp file next to the target (same directory, so the rename
// cannot cross file systems), writes it, fsyncs it, renames it over the target and fsyncs the directory.
// Readers therefore see either the old file or the complete new one, never a partial file; on failure the
// temp file is removed and an existing target is untouched. All functions are thread-safe (no shared state).

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

#include "tilam/core/result.h"

namespace tilam {

/// Writes `bytes` to `path` atomically. Errors name the path and the OS reason, e.g.
/// "out/map.pcd: cannot create a temp file in 'out': No such file or directory".
[[nodiscard]] Status writeFileAtomically(const std::filesystem::path& path, std::string_view bytes);

/// Writes a file through `write_temp`, then installs it atomically at `path`. For writers that only take a
/// file name: `write_temp` is given the path of an already created, empty temp file in the
/// target directory whose name ends with the target's extension (".map.tmp-1a2b3c.pcd" for "map.pcd"), and
/// must write the whole file there. When it returns an Error, the temp file is removed, `path` is untouched
/// and the Error is returned with `path` as context.
[[nodiscard]] Status writeFileAtomicallyWith(
    const std::filesystem::path& path, const std::function<Status(const std::filesystem::path& temp_path)>& write_temp);

/// The whole content of a file, e.g. Error "scans/000.pcd: cannot open: No such file or directory".
Result<std::string> readWholeFile(const std::filesystem::path& path);

}  // namespace tilam
