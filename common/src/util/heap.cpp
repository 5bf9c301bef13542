#include "rheo/util/heap.hpp"

#include <malloc.h>

namespace rheo::util {

bool keep_freed_heap_memory() {
  // An explicit trim threshold also fixes the mmap threshold (glibc stops adapting it), so set
  // both: allocations up to 32 MiB (glibc's largest adaptive value) come from the heap, which
  // keeps up to kKeptFreeHeapBytes of free memory at its top.
  const bool trim = mallopt(M_TRIM_THRESHOLD, kKeptFreeHeapBytes) == 1;
  const bool mmap = mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1;
  return trim && mmap;
}

}  // namespace rheo::util
