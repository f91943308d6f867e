#include "tilam/io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>  // renameat2, RENAME_EXCHANGE (glibc >= 2.28)
#include <system_error>

#include "file_util.h"

namespace tilam {
namespace io_detail {
namespace {

// A fresh 12-hex-digit tag: unique enough across threads (counter) and processes (pid, clock); O_EXCL and
// mkdir's EEXIST catch the remaining collisions.
std::string uniqueTag() {
  static std::atomic<std::uint64_t> counter{0};
  std::uint64_t x = static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  x ^= (static_cast<std::uint64_t>(::getpid()) << 32) ^ (counter.fetch_add(1) * 0x9E3779B97F4A7C15ull);
  // splitmix64 finaliser: spread the bits so consecutive tags do not share prefixes.
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  x ^= x >> 31;
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "%012llx", static_cast<unsigned long long>(x & 0xFFFFFFFFFFFFull));
  return buffer;
}

constexpr int kUniqueNameAttempts = 100;

// write(2) until everything is written; false with errno set on failure.
bool writeAll(int fd, std::string_view bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return true;
}

std::string dirForMessage(const std::filesystem::path& dir) { return dir.empty() ? "." : dir.string(); }

void removeQuietly(const std::filesystem::path& path) {
  std::error_code ignored;
  std::filesystem::remove(path, ignored);
}

// fsync + close the temp file and rename it over `path`; the caller removes the temp file on error.
Status installTemp(const std::filesystem::path& temp, const std::filesystem::path& path) {
  const int fd = ::open(temp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Error(path.string() + ": cannot reopen temp file '" + temp.string() + "': " + osError(errno));
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    return Error(path.string() + ": cannot sync temp file '" + temp.string() + "': " + osError(e));
  }
  ::close(fd);
  if (::rename(temp.c_str(), path.c_str()) != 0)
    return Error(path.string() + ": cannot rename temp file into place: " + osError(errno));
  return syncDirectory(path.parent_path());
}

}  // namespace

std::string osError(int errnum) { return std::generic_category().message(errnum); }

Result<std::filesystem::path> createUniqueFile(const std::filesystem::path& dir, std::string_view prefix,
                                               std::string_view suffix) {
  int last_errno = 0;
  for (int attempt = 0; attempt < kUniqueNameAttempts; ++attempt) {
    std::filesystem::path candidate = dir / (std::string(prefix) + uniqueTag() + std::string(suffix));
    const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      return candidate;
    }
    last_errno = errno;
    if (last_errno != EEXIST) break;
  }
  return Error("cannot create a temp file in '" + dirForMessage(dir) + "': " + osError(last_errno));
}

Result<std::filesystem::path> createUniqueDirectory(const std::string& base) {
  int last_errno = 0;
  for (int attempt = 0; attempt < kUniqueNameAttempts; ++attempt) {
    std::filesystem::path candidate = base + uniqueTag();
    if (::mkdir(candidate.c_str(), 0777) == 0) return candidate;
    last_errno = errno;
    if (last_errno != EEXIST) break;
  }
  return Error("cannot create a directory '" + base + "*': " + osError(last_errno));
}

Status syncDirectory(const std::filesystem::path& dir) {
  const std::string name = dirForMessage(dir);
  const int fd = ::open(name.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return Error(name + ": cannot open directory to sync it: " + osError(errno));
  const int rc = ::fsync(fd);
  const int e = errno;
  ::close(fd);
  // Some file systems cannot fsync directories (EINVAL); the rename itself has happened, so accept that.
  if (rc != 0 && e != EINVAL) return Error(name + ": cannot sync directory: " + osError(e));
  return Status::ok();
}

Status installDirectory(const std::filesystem::path& temp, const std::filesystem::path& dir, bool replace) {
  namespace fs = std::filesystem;
  const std::string name = dir.string();
  if (!replace) {
    if (::rename(temp.c_str(), dir.c_str()) != 0)
      return Error(name + ": cannot rename the written directory into place: " + osError(errno));
    return syncDirectory(dir.parent_path());
  }
  fs::path old_copy;
  if (::renameat2(AT_FDCWD, temp.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) == 0) {
    old_copy = temp;
  } else {
    if (errno != EINVAL && errno != ENOSYS)
      return Error(name + ": cannot exchange the written directory with the old one: " + osError(errno));
    auto aside = createUniqueDirectory(name + ".old-");
    if (!aside) return aside.error().withContext(name);
    if (::rename(dir.c_str(), aside->c_str()) != 0) {
      const int e = errno;
      std::error_code ignored;
      fs::remove(*aside, ignored);
      return Error(name + ": cannot move the old directory aside: " + osError(e));
    }
    if (::rename(temp.c_str(), dir.c_str()) != 0) {
      const int e = errno;
      (void)::rename(aside->c_str(), dir.c_str());
      return Error(name + ": cannot rename the written directory into place: " + osError(e));
    }
    old_copy = *aside;
  }
  TILAM_RETURN_IF_ERROR(syncDirectory(dir.parent_path()));
  std::error_code ec;
  fs::remove_all(old_copy, ec);
  if (ec)
    return Error(name + ": the directory was replaced, but the old copy '" + old_copy.string() +
                 "' could not be removed: " + ec.message());
  return Status::ok();
}

}  // namespace io_detail

Status writeFileAtomically(const std::filesystem::path& path, std::string_view bytes) {
  return writeFileAtomicallyWith(path, [&](const std::filesystem::path& temp) -> Status {
    const int fd = ::open(temp.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
    if (fd < 0) return Error("cannot open temp file '" + temp.string() + "': " + io_detail::osError(errno));
    if (!io_detail::writeAll(fd, bytes)) {
      const int e = errno;
      ::close(fd);
      return Error("cannot write temp file '" + temp.string() + "': " + io_detail::osError(e));
    }
    if (::close(fd) != 0) return Error("cannot close temp file '" + temp.string() + "': " + io_detail::osError(errno));
    return Status::ok();
  });
}

Status writeFileAtomicallyWith(const std::filesystem::path& path,
                               const std::function<Status(const std::filesystem::path& temp_path)>& write_temp) {
  if (!path.has_filename()) return Error(path.string() + ": not a file name");
  const std::filesystem::path dir = path.parent_path();
  const std::string prefix = "." + path.stem().string() + ".tmp-";
  auto temp = io_detail::createUniqueFile(dir, prefix, path.extension().string());
  if (!temp) return temp.error().withContext(path.string());
  Status status = write_temp(*temp);
  if (status) {
    status = io_detail::installTemp(*temp, path);
  } else {
    status = status.error().withContext(path.string());
  }
  if (!status) io_detail::removeQuietly(*temp);
  return status;
}

Result<std::string> readWholeFile(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Error(path.string() + ": cannot open: " + io_detail::osError(errno));
  std::string data;
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0)
    data.reserve(static_cast<std::size_t>(st.st_size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      return Error(path.string() + ": cannot read: " + io_detail::osError(e));
    }
    if (n == 0) break;
    data.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return data;
}

}  // namespace tilam
