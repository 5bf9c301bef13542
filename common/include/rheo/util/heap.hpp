#pragma once
// How this process's heap gives memory back to the kernel.

namespace rheo::util {

/// Freed heap memory of up to kKeptFreeHeapBytes stays with the process (glibc mallopt
/// M_TRIM_THRESHOLD and M_MMAP_THRESHOLD), instead of going back to the kernel after every
/// burst of allocations and being faulted in again at the next one. With glibc's defaults, each
/// SQLite write transaction of the Store (its statements prepared and freed) shrank and regrew
/// the heap: one attempt's two rows took 2.1 ms on this VM, 0.40 ms with the heap kept
/// (bench_sched; docs/benchmarks.md, "Scheduler"). Call once at the start of main(), before
/// threads start. Returns false when the C library refused a setting (the process then runs
/// with its defaults).
bool keep_freed_heap_memory();

/// Freed memory at the top of the heap beyond this is returned to the kernel.
inline constexpr int kKeptFreeHeapBytes = 64 << 20;

}  // namespace rheo::util
