// Networked (label "networked"): real processes over real UDP multicast on loopback.
// The camera service publishes ~2.2 MB RGB-D frames at 30 Hz for 10 s; a tracker process
// receives them; lcm-logger records the bus. Then lcm-logplayer plays the log back and a
// subscriber receives every frame. Run it through tests/integration/run_in_netns.sh, which
// gives it a network namespace of its own with a multicast route on lo.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <set>

#include "aurora/rgbd_frame_t.hpp"
#include "aurora/service_status_t.hpp"
#include "common/bus/bus.h"
#include "common/bus/channels.h"
#include "common/bus/event_loop.h"
#include "common/testing/subprocess.h"

namespace aurora {
namespace {

constexpr int kFrames = 300;  // 10 s at 30 Hz

std::string TempDir() {
  char tmpl[] = "/tmp/aurora_udpm_XXXXXX";
  const char* d = mkdtemp(tmpl);
  return d == nullptr ? "" : d;
}

std::string Url() {
  // A port of this test's own: nothing else on the host hears it (ttl=0 keeps it local).
  return "udpm://239.255.76.67:" + std::to_string(7700 + getpid() % 200) +
         "?ttl=0&recv_buf_size=8388608";
}

std::string Bin(const std::string& name) { return std::string(AURORA_BIN_DIR) + "/" + name; }

// Latest heartbeat of each service, and every frame seen, on one bus.
struct Listener {
  explicit Listener(const std::string& url)
      : lcm(url), bus(&lcm, bus::BusOptions{"test", 5, 1000}), loop(&lcm) {
    bus.Subscribe<aurora::service_status_t>(channels::kStatus,
                                            [this](const auto& s) { status[s.service] = s; });
    bus.Subscribe<aurora::rgbd_frame_t>(channels::kRgbd, [this](const aurora::rgbd_frame_t& f) {
      seqs.insert(f.seq);
      ++frames;
      bytes = f.getEncodedSize();
    });
  }
  int64_t Counter(const std::string& service, const std::string& name) const {
    auto it = status.find(service);
    if (it == status.end()) return -1;
    for (int i = 0; i < it->second.num_counters; ++i) {
      if (it->second.counter_name[i] == name) return it->second.counter_value[i];
    }
    return -1;
  }
  lcm::LCM lcm;
  bus::Bus bus;
  bus::EventLoop loop;
  std::map<std::string, aurora::service_status_t> status;
  std::set<int64_t> seqs;
  int64_t frames = 0;
  int bytes = 0;
};

TEST(UdpmMultiprocessTest, TwoMegabyteFramesAt30HzArriveRecordedAndReplayed) {
  const std::string dir = TempDir();
  ASSERT_FALSE(dir.empty());
  const std::string url = Url();
  const std::string log = dir + "/session.lcmlog";
  {
    std::ofstream camera_config(dir + "/camera.pbtxt");
    camera_config
        << "rig_calibration_file: \"" << AURORA_TEST_CONFIG_DIR
        << "/rig_calibration.pbtxt\"\nsource: TEST_PATTERN\nframe_rate_hz: 30\ncompression: RAW\n"
        << "test_pattern { num_frames: " << kFrames << " }\n";
  }
  Listener listener(url);
  ASSERT_TRUE(listener.lcm.good()) << "no multicast route? run through run_in_netns.sh";

  testing::Subprocess logger({"lcm-logger", "--lcm-url=" + url, "--quiet", "--force", log},
                             dir + "/logger.log");
  testing::Subprocess tracker({Bin("aurora-tracker"), "--lcm-url", url}, dir + "/tracker.log");
  ASSERT_TRUE(logger.started() && tracker.started());
  // Subscribers first: wait for the tracker's first heartbeat.
  ASSERT_TRUE(listener.loop.RunUntil([&] { return listener.status.count("tracker") > 0; }, 10));
  listener.loop.RunFor(0.3);

  testing::Subprocess camera(
      {Bin("aurora-camera"), "--config", dir + "/camera.pbtxt", "--lcm-url", url},
      dir + "/camera.log");
  ASSERT_TRUE(camera.started());
  ASSERT_TRUE(listener.loop.RunUntil(
      [&] { return listener.Counter("camera", "frames_published") == kFrames; }, 30))
      << "camera published " << listener.Counter("camera", "frames_published");
  listener.loop.RunFor(1.0);  // the tail, and one more heartbeat of the tracker

  // Publishers first, the logger last (it only flushes while messages arrive).
  camera.Signal(SIGINT);
  tracker.Signal(SIGINT);
  ASSERT_TRUE(camera.Wait(10).has_value());
  ASSERT_TRUE(tracker.Wait(10).has_value());
  listener.loop.RunFor(0.5);
  logger.Signal(SIGINT);
  ASSERT_TRUE(logger.Wait(10).has_value());

  EXPECT_GT(listener.bytes, 2'000'000) << "frames should be over 2 MB";
  EXPECT_EQ(listener.frames, kFrames);
  EXPECT_EQ(static_cast<int>(listener.seqs.size()), kFrames);
  EXPECT_EQ(listener.Counter("tracker", "frames_received"), kFrames);
  EXPECT_EQ(listener.Counter("tracker", "frames_missing"), 0);
  EXPECT_EQ(listener.status["tracker"].decode_failures, 0);
  EXPECT_EQ(listener.status["tracker"].state, aurora::service_status_t::STATE_STOPPING);

  // The log holds every frame, in order.
  std::vector<int64_t> logged;
  {
    lcm::LogFile file(log, "r");
    ASSERT_TRUE(file.good()) << log;
    while (const lcm::LogEvent* e = file.readNextEvent()) {
      if (e->channel != channels::kRgbd) continue;
      aurora::rgbd_frame_t f;
      ASSERT_EQ(f.decode(e->data, 0, e->datalen), e->datalen);
      logged.push_back(f.seq);
    }
  }
  ASSERT_EQ(static_cast<int>(logged.size()), kFrames);
  for (int i = 0; i < kFrames; ++i) EXPECT_EQ(logged[i], i);

  // lcm-logplayer plays it back; a fresh subscriber receives every frame.
  Listener replay(url);
  testing::Subprocess player({"lcm-logplayer", "--speed=2", "--lcm-url=" + url, log},
                             dir + "/player.log");
  ASSERT_TRUE(player.started());
  replay.loop.RunUntil([&] { return replay.frames >= kFrames || player.Wait(0).has_value(); }, 40);
  replay.loop.RunFor(0.5);
  EXPECT_EQ(replay.frames, kFrames);
  EXPECT_EQ(static_cast<int>(replay.seqs.size()), kFrames);
  std::printf("frames: %d of %.2f MB live, %zu logged, %lld replayed\n", kFrames,
              listener.bytes / 1e6, logged.size(), static_cast<long long>(replay.frames));
}

}  // namespace
}  // namespace aurora
