#pragma once
// How the tilam process takes its memory. tilam runs for tens of milliseconds on clouds of a few megabytes, and
// on virtual machines a page fault on fresh memory costs microseconds: faulting in the clouds, trees and
// correspondences 4 KiB at a time took longer than the registration itself (`tilam bench startup`).

namespace tilam::cli {

/// Serves every thread's allocations from one heap that is never trimmed and is backed by transparent huge
/// pages where the kernel offers them (its "madvise" mode, Debian's default), so that the working set faults in
/// 2 MiB at a time. Call once, first thing in main. Without huge pages it only keeps freed memory for reuse.
void prepareProcessHeap();

}  // namespace tilam::cli
