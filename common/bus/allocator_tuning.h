#pragma once

#include "common/wire/wire_only.h"

namespace aurora::bus {

// glibc serves blocks over 128 KiB-32 MiB with fresh mmap()s and returns them on free, so
// every multi-MB frame buffer is page-faulted in again (on a VM, ~20 ms per 2 MB frame
// instead of ~1 ms: `./aurora bench bus`). Keeping such blocks in the heap avoids that.
// Called once at start-up by every service main and by the in-process tools.
void KeepLargeBuffersInHeap();

// Gives the heap's free pages back to the system (malloc_trim). With KeepLargeBuffersInHeap
// the heap never shrinks by itself, so a service's RSS would stay at the high water of the
// largest episode of its session (`./aurora bench fusion_memory`: fusion's heap in use is the
// same episode after episode, its RSS +7.7 % over 35 episodes, all of it when one episode had
// 113 keyframes against 62-90). A service calls this where it has just dropped an episode's
// state, so that its RSS follows the episode it works on. Costs ~1 ms and the page faults of
// touching the memory again.
void ReturnFreeMemory();

}  // namespace aurora::bus
