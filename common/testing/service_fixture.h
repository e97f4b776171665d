#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <vector>

#include "common/bus/bus.h"
#include "common/bus/channels.h"
#include "common/bus/event_loop.h"
#include "common/bus/service_context.h"
#include "common/bus/status_reporter.h"
#include "common/config/config_loader.h"

namespace aurora::testing {

// Runs one service on an in-process memq:// bus with its own loop, and gives the test a
// second Bus on the same LCM instance (memq is per instance) to publish and capture with.
//
//   class TrackerTest : public ServiceFixture<TrackerService, TrackerOptions> {};
//   TEST_F(TrackerTest, X) { Start("pose_source: TRUE_POSE"); ... }
template <class Service, class Options>
class ServiceFixture : public ::testing::Test {
 protected:
  ServiceFixture()
      : lcm_("memq://"),
        service_bus_(&lcm_, bus::BusOptions{"dut", 3600, 1000}),
        probe_(&lcm_, bus::BusOptions{"probe", 3600, 1000}),
        loop_(&lcm_) {}

  // Parses `config_text` strictly (as a file in `config_dir`) and constructs the service.
  void Start(const std::string& config_text,
             const std::string& config_dir = AURORA_TEST_CONFIG_DIR) {
    ASSERT_TRUE(lcm_.good());
    config::ParseConfigText(config_text, config_dir + "/inline.pbtxt", &options_);
    status_ = std::make_unique<bus::StatusReporter>("dut", 1.0, &service_bus_, &loop_);
    dut_ = std::make_unique<Service>(
        options_,
        bus::ServiceContext{config_dir + "/inline.pbtxt", &service_bus_, &loop_, status_.get()});
  }

  // Every message of type M published on `channel` from now on.
  template <class M>
  std::shared_ptr<std::vector<M>> Capture(const std::string& channel) {
    auto out = std::make_shared<std::vector<M>>();
    probe_.Subscribe<M>(channel, [out](const M& m) { out->push_back(m); });
    return out;
  }

  template <class M>
  void Publish(const std::string& channel, const M& msg) {
    ASSERT_TRUE(probe_.Publish(channel, msg));
  }
  void PublishBytes(const std::string& channel, const std::vector<uint8_t>& bytes) {
    ASSERT_TRUE(probe_.PublishRaw(channel, bytes.data(), static_cast<int>(bytes.size())));
  }

  bool SpinUntil(const std::function<bool()>& done, double timeout_s = 5.0) {
    return loop_.RunUntil(done, timeout_s);
  }
  void Spin(double seconds) { loop_.RunFor(seconds); }

  lcm::LCM lcm_;
  bus::Bus service_bus_;
  bus::Bus probe_;
  bus::EventLoop loop_;
  Options options_;
  std::unique_ptr<bus::StatusReporter> status_;
  std::unique_ptr<Service> dut_;
};

// The bytes of an encoded lcm-gen message.
template <class M>
std::vector<uint8_t> Encode(const M& msg) {
  std::vector<uint8_t> bytes(static_cast<size_t>(msg.getEncodedSize()));
  msg.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  return bytes;
}

}  // namespace aurora::testing
