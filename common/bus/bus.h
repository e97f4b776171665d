#pragma once

#include <cstdint>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <vector>

#include "common/bus/fault_injection.h"
#include "common/wire/wire_only.h"

namespace aurora::bus {

struct BusCounters {
  int64_t received = 0;  // messages that reached a subscription
  int64_t handled = 0;   // decoded and handled without an exception
  int64_t published = 0;
  int64_t publish_failures = 0;
  int64_t decode_failures = 0;     // dropped: truncated, garbage, wrong type
  int64_t handler_exceptions = 0;  // a handler threw; caught here, never inside LCM's C frames
  int64_t injected_drops = 0;      // fault injection (AURORA_FAULTS): not sent
  int64_t injected_duplicates = 0;
  int64_t injected_reorders = 0;
};

struct BusOptions {
  std::string owner = "aurora";            // shown in log lines ("[tracker] ...")
  double decode_error_log_interval_s = 5;  // at most one log line per channel per interval
  int queue_capacity = 30;                 // LCM's per-subscription queue
  // Faults injected on publications (tests only); by default from AURORA_FAULTS.
  FaultSpec faults = FaultSpecFromEnvironment();
};

// Typed publish/subscribe over an lcm::LCM that is given (udpm://, memq://, file://).
// A message that fails to decode is dropped and counted, with a rate-limited log line; a
// handler's exception is caught, counted and kept as last_error(): nothing escapes into
// LCM's C callback frames. LCM 1.3.1 has no lambda subscriptions, so each subscription is a
// record with a static trampoline.
class Bus {
 public:
  Bus(lcm::LCM* lcm, BusOptions options);
  ~Bus();
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  // `Message` is an lcm-gen type. `handler` runs on the event loop's thread.
  template <class Message>
  void Subscribe(const std::string& channel, std::function<void(const Message&)> handler);

  // Encodes and publishes; false (and counted) when LCM refuses.
  template <class Message>
  bool Publish(const std::string& channel, const Message& message);
  bool PublishRaw(const std::string& channel, const void* data, int size);

  const BusCounters& counters() const { return counters_; }
  const std::string& last_error() const { return last_error_; }
  lcm::LCM* lcm() { return lcm_; }

 private:
  // How a subscription turns bytes into a handler call. Returns "" on success, else why
  // the bytes could not be decoded.
  using DecodeAndHandle = std::function<std::string(const void* data, int size)>;

  struct Subscription {
    Bus* bus = nullptr;
    std::string channel;
    std::string type_name;
    DecodeAndHandle decode_and_handle;
    lcm::Subscription* lcm_subscription = nullptr;
    // Rate-limited logging of decode failures.
    int64_t failures_since_log = 0;
    double last_log_s = -1e300;
  };

  void AddSubscription(std::unique_ptr<Subscription> sub);
  bool SendRaw(const std::string& channel, const void* data, int size);
  static void Dispatch(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                       Subscription* sub);
  void OnDecodeFailure(Subscription* sub, const std::string& why, int size);
  void OnHandlerException(const Subscription& sub, const std::string& what);

  lcm::LCM* lcm_;
  BusOptions options_;
  BusCounters counters_;
  std::string last_error_;
  std::vector<std::unique_ptr<Subscription>> subscriptions_;
  std::vector<uint8_t> publish_buffer_;
  std::unique_ptr<FaultInjector> faults_;  // null unless faults are configured
};

// Reads the 8-byte fingerprint an lcm-gen message starts with (big-endian).
int64_t ReadFingerprint(const void* data, int size);

// Decodes an lcm-gen message strictly (fingerprint, length, no trailing bytes); "" on
// success, else the reason. For subscriptions and for readers of recorded logs.
template <class Message>
std::string DecodeMessage(const void* data, int size, Message* out) {
  if (size < 8) return "truncated: " + std::to_string(size) + " bytes, no fingerprint";
  const int64_t fingerprint = ReadFingerprint(data, size);
  if (fingerprint != Message::getHash()) return "wrong type or garbage (fingerprint mismatch)";
  int used = -1;
  try {
    used = out->decode(data, 0, size);
  } catch (const std::exception& e) {  // e.g. a garbage array length: bad_alloc
    return std::string("malformed: ") + e.what();
  }
  if (used < 0) return "truncated or malformed (" + std::to_string(size) + " bytes)";
  if (used != size) {
    return "malformed: " + std::to_string(size - used) + " trailing bytes after the message";
  }
  return "";
}

template <class Message>
void Bus::Subscribe(const std::string& channel, std::function<void(const Message&)> handler) {
  auto sub = std::make_unique<Subscription>();
  sub->channel = channel;
  sub->type_name = Message::getTypeName();
  sub->decode_and_handle = [handler = std::move(handler)](const void* data, int size) {
    Message msg;
    std::string why = DecodeMessage(data, size, &msg);
    if (why.empty()) handler(msg);
    return why;
  };
  AddSubscription(std::move(sub));
}

template <class Message>
bool Bus::Publish(const std::string& channel, const Message& message) {
  const int size = message.getEncodedSize();
  if (publish_buffer_.size() < static_cast<size_t>(size)) publish_buffer_.resize(size);
  if (message.encode(publish_buffer_.data(), 0, size) != size) {
    ++counters_.publish_failures;
    last_error_ = "encode failed for " + channel;
    return false;
  }
  return PublishRaw(channel, publish_buffer_.data(), size);
}

}  // namespace aurora::bus
