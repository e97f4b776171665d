#include "services/tracker/core/frame_sequence_monitor.h"

namespace aurora::tracker {

int64_t FrameSequenceMonitor::Observe(int64_t seq) {
  ++received_;
  if (received_ > 1 && seq == 0 && last_seq_ > 0) {
    ++restarts_;
    last_seq_ = 0;
    return 0;
  }
  if (received_ > 1 && seq <= last_seq_) {
    ++out_of_order_;
    return 0;
  }
  // The first frame may start anywhere (a tracker started late is not a loss).
  const int64_t gap = received_ == 1 ? 0 : seq - last_seq_ - 1;
  missing_ += gap;
  last_seq_ = seq;
  return gap;
}

}  // namespace aurora::tracker
