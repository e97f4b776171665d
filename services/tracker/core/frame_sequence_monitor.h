#pragma once

#include <cstdint>

namespace aurora::tracker {

// Watches a stream of sequence numbers for gaps (lost frames) and reordering. A sequence
// that starts again at 0 is a restarted source (e.g. a respawned camera), not reordering.
class FrameSequenceMonitor {
 public:
  // Returns the number of frames missing just before `seq` (0 when it follows directly).
  int64_t Observe(int64_t seq);

  int64_t received() const { return received_; }
  int64_t missing() const { return missing_; }
  int64_t out_of_order() const { return out_of_order_; }
  int64_t restarts() const { return restarts_; }
  int64_t last_seq() const { return last_seq_; }

 private:
  int64_t received_ = 0;
  int64_t missing_ = 0;
  int64_t out_of_order_ = 0;
  int64_t restarts_ = 0;
  int64_t last_seq_ = -1;
};

}  // namespace aurora::tracker
