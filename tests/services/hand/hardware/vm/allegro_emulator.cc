#include "tests/services/hand/hardware/vm/allegro_emulator.h"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>

#include "common/clock/clock.h"
#include "services/hand/core/allegro_protocol.h"

namespace aurora::hand::testing {
namespace {

namespace ag = allegro;

}  // namespace

AllegroEmulator::AllegroEmulator(const Options& options)
    : options_(options), q_(options.start_rad) {
  fd_ = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd_ < 0) return;
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex(options_.interface.c_str()));
  if (addr.can_ifindex == 0 || bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    close(fd_);
    fd_ = -1;
    return;
  }
  ok_ = true;
  thread_ = std::thread([this] { Run(); });
}

AllegroEmulator::~AllegroEmulator() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0) close(fd_);
}

void AllegroEmulator::SetFingerSilent(int finger, bool silent) {
  std::lock_guard<std::mutex> lock(mutex_);
  silent_[finger] = silent;
}

void AllegroEmulator::SendErrorFrame(uint32_t error_class, uint8_t data1) {
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | error_class;
  f.can_dlc = 8;
  f.data[1] = data1;
  if (write(fd_, &f, sizeof f) != sizeof f) {
    // The test sees the missing effect.
  }
}

bool AllegroEmulator::system_on() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return on_;
}
int AllegroEmulator::period_ms() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return period_ms_;
}
int64_t AllegroEmulator::torque_frames() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return torque_frames_;
}
int64_t AllegroEmulator::system_off_frames() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return off_frames_;
}
int64_t AllegroEmulator::pose_frames_sent() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pose_frames_;
}
sim::JointVector AllegroEmulator::positions() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return q_;
}
std::array<int16_t, 16> AllegroEmulator::pwm() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pwm_;
}

void AllegroEmulator::Run() {
  const int id = options_.hand_id;
  int64_t last_us = clock::MonotonicUs();
  int64_t next_stream_us = last_us;
  while (!stop_) {
    int wait_ms = 1;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (on_ && period_ms_ > 0) {
        wait_ms =
            static_cast<int>(std::max<int64_t>(0, (next_stream_us - clock::MonotonicUs()) / 1000));
      }
    }
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, wait_ms) > 0) {
      can_frame f{};
      if (read(fd_, &f, sizeof f) == sizeof f && !(f.can_id & (CAN_ERR_FLAG | CAN_EFF_FLAG))) {
        const uint32_t cid = f.can_id & CAN_SFF_MASK;
        if (ag::HandIdOf(cid) == id) {
          const uint8_t cmd = ag::CommandOf(cid);
          std::lock_guard<std::mutex> lock(mutex_);
          if (cmd == ag::kSystemOn) {
            on_ = true;
            next_stream_us = clock::MonotonicUs();
          } else if (cmd == ag::kSystemOff) {
            on_ = false;
            ++off_frames_;
            pwm_.fill(0);
          } else if (cmd == ag::kSetPeriod && f.can_dlc >= 1) {
            period_ms_ = f.data[0];
          } else if (cmd >= ag::kSetTorque && cmd < ag::kSetTorque + 4 && f.can_dlc == 8) {
            const int finger = cmd - ag::kSetTorque;
            for (int k = 0; k < 4; ++k) {
              pwm_[4 * finger + k] = static_cast<int16_t>(
                  static_cast<uint16_t>(f.data[2 * k] | (f.data[2 * k + 1] << 8)));
            }
            ++torque_frames_;
          }
        }
      }
    }
    const int64_t now = clock::MonotonicUs();
    std::lock_guard<std::mutex> lock(mutex_);
    const double dt_s = (now - last_us) * 1e-6;
    last_us = now;
    if (on_) {
      for (int j = 0; j < 16; ++j) q_[j] += pwm_[j] * options_.rad_s_per_pwm * dt_s;
    }
    if (!on_ || period_ms_ <= 0 || now < next_stream_us) continue;
    next_stream_us += period_ms_ * 1000;
    if (next_stream_us < now) next_stream_us = now + period_ms_ * 1000;
    for (int finger = 0; finger < 4; ++finger) {
      if (silent_[finger]) continue;
      ag::FingerPose pose{
          finger, {q_[4 * finger], q_[4 * finger + 1], q_[4 * finger + 2], q_[4 * finger + 3]}};
      const ag::CanFrame out = ag::EncodeFingerPose(id, pose);
      can_frame w{};
      w.can_id = out.id;
      w.can_dlc = out.dlc;
      std::memcpy(w.data, out.data.data(), 8);
      if (write(fd_, &w, sizeof w) == sizeof w) ++pose_frames_;
    }
  }
}

}  // namespace aurora::hand::testing
