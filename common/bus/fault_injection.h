#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "common/wire/wire_only.h"

namespace aurora::bus {

// Faults injected on a bus's publications, for tests of the rig's robustness (the fault
// tests, `faults` label): each message is dropped with probability `drop`, else published
// twice with probability `duplicate`, else held back and published after the next one with
// probability `reorder`. Seeded, one stream per channel: the k-th publication on a channel
// meets the same fault in every run, however the process's channels interleave (with one
// stream for all, the keyframes a 10 % drop hit depended on the frames' timing, and one run
// in ~40 lost none of them).
struct FaultSpec {
  double drop = 0;
  double duplicate = 0;
  double reorder = 0;
  uint64_t seed = 1;
  bool any() const { return drop > 0 || duplicate > 0 || reorder > 0; }
};

// "drop=0.1,duplicate=0.01,reorder=0.01,seed=7" (any subset; "" = none).
// @throws std::invalid_argument naming the bad item.
FaultSpec ParseFaultSpec(const std::string& text);

// The spec in the environment variable AURORA_FAULTS (none when unset).
// @throws std::invalid_argument naming the variable and the bad item.
FaultSpec FaultSpecFromEnvironment();

class FaultInjector {
 public:
  // `salt` (e.g. the bus owner's name) gives each process its own stream.
  FaultInjector(const FaultSpec& spec, const std::string& salt);

  struct Message {
    std::string channel;
    std::vector<uint8_t> bytes;
  };
  // What to send now for one publication, in order (empty: dropped).
  std::vector<Message> Apply(const std::string& channel, const void* data, int size);

  int64_t dropped() const { return dropped_; }
  int64_t duplicated() const { return duplicated_; }
  int64_t reordered() const { return reordered_; }

 private:
  FaultSpec spec_;
  std::string salt_;
  std::map<std::string, std::mt19937_64> rng_by_channel_;
  std::vector<Message> held_;  // a message waiting to go out after the next one
  int64_t dropped_ = 0, duplicated_ = 0, reordered_ = 0;
};

}  // namespace aurora::bus
