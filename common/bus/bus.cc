#include "common/bus/bus.h"

#include <cstdio>
#include <stdexcept>

#include "common/clock/clock.h"

namespace aurora::bus {
using clock::MonotonicSeconds;
using clock::WallClockUtime;

int64_t ReadFingerprint(const void* data, int size) {
  if (size < 8) return 0;
  const auto* b = static_cast<const uint8_t*>(data);
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | b[i];
  return static_cast<int64_t>(v);
}

Bus::Bus(lcm::LCM* lcm, BusOptions options) : lcm_(lcm), options_(std::move(options)) {
  if (options_.faults.any()) {
    faults_ = std::make_unique<FaultInjector>(options_.faults, options_.owner);
    std::fprintf(
        stderr,
        "[%s] fault injection on every publication: drop %.3f, duplicate %.3f, reorder %.3f\n",
        options_.owner.c_str(), options_.faults.drop, options_.faults.duplicate,
        options_.faults.reorder);
  }
}

Bus::~Bus() {
  for (auto& sub : subscriptions_) {
    if (sub->lcm_subscription != nullptr) lcm_->unsubscribe(sub->lcm_subscription);
  }
}

void Bus::AddSubscription(std::unique_ptr<Subscription> sub) {
  sub->bus = this;
  sub->lcm_subscription = lcm_->subscribeFunction(sub->channel, &Bus::Dispatch, sub.get());
  if (sub->lcm_subscription == nullptr) {
    throw std::runtime_error("cannot subscribe to " + sub->channel);
  }
  sub->lcm_subscription->setQueueCapacity(options_.queue_capacity);
  subscriptions_.push_back(std::move(sub));
}

bool Bus::PublishRaw(const std::string& channel, const void* data, int size) {
  if (faults_) {
    const std::vector<FaultInjector::Message> out = faults_->Apply(channel, data, size);
    counters_.injected_drops = faults_->dropped();
    counters_.injected_duplicates = faults_->duplicated();
    counters_.injected_reorders = faults_->reordered();
    bool ok = true;
    for (const FaultInjector::Message& m : out)
      ok = SendRaw(m.channel, m.bytes.data(), static_cast<int>(m.bytes.size())) && ok;
    return ok;
  }
  return SendRaw(channel, data, size);
}

bool Bus::SendRaw(const std::string& channel, const void* data, int size) {
  if (lcm_->publish(channel, data, static_cast<unsigned int>(size)) != 0) {
    ++counters_.publish_failures;
    last_error_ = "publish failed on " + channel + " (" + std::to_string(size) + " bytes)";
    return false;
  }
  ++counters_.published;
  return true;
}

// Called from inside LCM's C frames: nothing may escape.
void Bus::Dispatch(const lcm::ReceiveBuffer* rbuf, const std::string& channel, Subscription* sub) {
  Bus* bus = sub->bus;
  ++bus->counters_.received;
  try {
    const std::string why = sub->decode_and_handle(rbuf->data, static_cast<int>(rbuf->data_size));
    if (!why.empty()) {
      bus->OnDecodeFailure(sub, why, static_cast<int>(rbuf->data_size));
      return;
    }
    ++bus->counters_.handled;
  } catch (const std::exception& e) {
    bus->OnHandlerException(*sub, e.what());
  } catch (...) {
    bus->OnHandlerException(*sub, "non-std exception");
  }
  (void)channel;
}

void Bus::OnDecodeFailure(Subscription* sub, const std::string& why, int size) {
  ++counters_.decode_failures;
  ++sub->failures_since_log;
  last_error_ = "dropped a message on " + sub->channel + " (" + sub->type_name + "): " + why;
  const double now_s = MonotonicSeconds();
  if (now_s - sub->last_log_s >= options_.decode_error_log_interval_s) {
    std::fprintf(stderr,
                 "[%s] dropped %lld undecodable message(s) on %s (%s); last: %d bytes, %s\n",
                 options_.owner.c_str(), static_cast<long long>(sub->failures_since_log),
                 sub->channel.c_str(), sub->type_name.c_str(), size, why.c_str());
    sub->failures_since_log = 0;
    sub->last_log_s = now_s;
  }
}

void Bus::OnHandlerException(const Subscription& sub, const std::string& what) {
  ++counters_.handler_exceptions;
  last_error_ = "handler for " + sub.channel + " threw: " + what;
  std::fprintf(stderr, "[%s] %s\n", options_.owner.c_str(), last_error_.c_str());
}

}  // namespace aurora::bus
