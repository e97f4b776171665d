#pragma once

#include "common/wire/wire_only.h"

namespace aurora::bus {

// glibc serves blocks over 128 KiB-32 MiB with fresh mmap()s and returns them on free, so
// every multi-MB frame buffer is page-faulted in again (on a VM, ~20 ms per 2 MB frame
// instead of ~1 ms: `./aurora bench bus`). Keeping such blocks in the heap avoids that.
// Called once at start-up by every service main and by the in-process tools.
void KeepLargeBuffersInHeap();

}  // namespace aurora::bus
