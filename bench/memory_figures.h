#pragma once

// The memory benches' figures of this process: RSS from /proc and glibc's heap (mallinfo2).

#include <malloc.h>

#include <fstream>
#include <string>

namespace aurora::bench {

// VmRSS in MB, or -1 when /proc does not say.
inline double RssMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return -1;
}

struct Heap {
  double in_use_mb;  // allocated blocks, in the heap and mmapped
  double arena_mb;   // the heap's size
};

inline Heap HeapNow() {
  const struct mallinfo2 m = mallinfo2();
  return {(static_cast<double>(m.uordblks) + static_cast<double>(m.hblkhd)) / 1048576.0,
          static_cast<double>(m.arena) / 1048576.0};
}

}  // namespace aurora::bench
