#include "cli/process_memory.h"

#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>

namespace tilam::cli {

void prepareProcessHeap() {
  constexpr std::size_t kMiB = std::size_t{1} << 20;
  constexpr std::size_t kHeap = 256 * kMiB;  // address space only: pages are faulted in as they are used
  constexpr std::uintptr_t kHugePage = 2 * kMiB;
  // One arena for all threads (the registration's TBB workers allocate too), large blocks from the heap
  // rather than from mmap (which would return them to the kernel on free), no trimming.
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_MMAP_THRESHOLD, static_cast<int>(kHeap));
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(4 * kHeap));
  // Grow the heap once, then mark it for huge pages; freeing keeps it for every later allocation.
  auto* begin = static_cast<char*>(sbrk(0));
  void* block = std::malloc(kHeap - kMiB);
  auto* end = static_cast<char*>(sbrk(0));
  std::free(block);
  if (block == nullptr || end <= begin) return;
  const std::uintptr_t first = (reinterpret_cast<std::uintptr_t>(begin) + kHugePage - 1) & ~(kHugePage - 1);
  const std::uintptr_t last = reinterpret_cast<std::uintptr_t>(end) & ~(kHugePage - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

}  // namespace tilam::cli
