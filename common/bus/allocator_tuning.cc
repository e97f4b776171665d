#include "common/bus/allocator_tuning.h"

#include <malloc.h>

namespace aurora::bus {

void KeepLargeBuffersInHeap() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
}

void ReturnFreeMemory() { malloc_trim(0); }

}  // namespace aurora::bus
