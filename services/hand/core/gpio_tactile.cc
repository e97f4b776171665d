#include "services/hand/core/gpio_tactile.h"

#include <gpiod.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <utility>

#include "common/clock/clock.h"
#include "common/config/config_loader.h"

namespace aurora::hand {
namespace {

constexpr const char* kConsumer = "aurora-hand";

bool IsOffset(const std::string& s) {
  if (s.empty() || s.size() > 6) return false;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

}  // namespace

GpioTactile::GpioTactile(const config::GpioOptions& options, const std::string& config_path)
    : options_(options), config_path_(config_path) {
  if (options_.fsr_lines_size() != sim::kNumTactile) {
    throw config::ConfigError(config_path + ": field 'gpio.fsr_lines' needs " +
                              std::to_string(sim::kNumTactile) + " lines, got " +
                              std::to_string(options_.fsr_lines_size()));
  }
  chip_ = gpiod_chip_open_lookup(options_.chip().c_str());
  if (chip_ == nullptr) {
    const int e = errno;
    throw HardwareError("GPIO chip '" + options_.chip() + "' (field 'gpio.chip' in " + config_path +
                        ") cannot be opened (" + std::strerror(e) + "); see `gpiodetect`" +
                        (e == ENOENT ? " — no such chip (is the GPIO driver loaded?)" : ""));
  }
  chip_name_ = gpiod_chip_name(chip_);
  try {
    for (int i = 0; i < options_.fsr_lines_size(); ++i) {
      gpiod_line* l = Line(options_.fsr_lines(i), "gpio.fsr_lines[" + std::to_string(i) + "]");
      if (gpiod_line_request_input(l, kConsumer) != 0) {
        throw HardwareError("GPIO line '" + options_.fsr_lines(i) + "' on " + chip_name_ +
                            " (gpio.fsr_lines[" + std::to_string(i) + "]) cannot be requested (" +
                            std::strerror(errno) + "): in use by another program?");
      }
      fsr_.push_back(l);
    }
    // One edge direction per line, never both: for a both-edges request the kernel (uAPI v1,
    // lineevent_irq_thread) labels each event by reading the level when its interrupt thread
    // runs, so a pulse already over by then reads as two edges of the other kind and its
    // press (or trip) is lost. With one direction every event is that edge, however short the
    // pulse; the e-stop's release is judged by the level at every sample (debounced anyway).
    auto request_edges = [this](const std::string& spec, const std::string& field, bool rising) {
      gpiod_line* l = Line(spec, field);
      if ((rising ? gpiod_line_request_rising_edge_events(l, kConsumer)
                  : gpiod_line_request_falling_edge_events(l, kConsumer)) != 0) {
        throw HardwareError("GPIO line '" + spec + "' on " + chip_name_ + " (" + field +
                            ") cannot be requested for edge events (" + std::strerror(errno) +
                            "): in use by another program?");
      }
      return l;
    };
    if (!options_.estop_line().empty()) {
      estop_ = request_edges(options_.estop_line(), "gpio.estop_line",
                             options_.estop_engaged_level() == 1);  // the engaging edge
      estop_what_ = "e-stop line '" + options_.estop_line() + "' (offset " +
                    std::to_string(gpiod_line_offset(estop_)) + ") on " + chip_name_;
    }
    if (!options_.rearm_line().empty()) {
      rearm_ = request_edges(options_.rearm_line(), "gpio.rearm_line", true);
    }
    wake_fd_ = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    if (wake_fd_ < 0) throw HardwareError(std::string("eventfd: ") + std::strerror(errno));
  } catch (...) {
    gpiod_chip_close(chip_);  // releases every requested line
    chip_ = nullptr;
    throw;
  }
  start_us_ = clock::MonotonicUs();
  if (estop_ != nullptr) ReadEstopLevel(start_us_);  // engaged at start-up: stopped at once
  thread_ = std::thread([this] { Run(); });
}

GpioTactile::~GpioTactile() {
  SetEstopCallback(nullptr);
  stop_ = true;
  if (wake_fd_ >= 0) {
    const uint64_t one = 1;
    if (write(wake_fd_, &one, sizeof one) < 0) {
      // The thread also ends at its next sample.
    }
  }
  if (thread_.joinable()) thread_.join();
  if (wake_fd_ >= 0) close(wake_fd_);
  if (chip_ != nullptr) gpiod_chip_close(chip_);
}

gpiod_line* GpioTactile::Line(const std::string& spec, const std::string& field) {
  gpiod_line* l = IsOffset(spec)
                      ? gpiod_chip_get_line(chip_, static_cast<unsigned>(std::stoi(spec)))
                      : gpiod_chip_find_line(chip_, spec.c_str());
  if (l == nullptr) {
    throw HardwareError("GPIO line '" + spec + "' (field '" + field + "' in " + config_path_ +
                        ") is not on chip " + chip_name_ + " (" +
                        std::to_string(gpiod_chip_num_lines(chip_)) + " lines); see `gpioinfo " +
                        chip_name_ + "`");
  }
  return l;
}

GpioSnapshot GpioTactile::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

double GpioTactile::measured_rate_hz() const {
  const double s = (clock::MonotonicUs() - start_us_) * 1e-6;
  return s > 0 ? snapshot().samples / s : 0;
}

void GpioTactile::SetEstopCallback(std::function<void(int64_t steady_us)> on_trip) {
  std::lock_guard<std::mutex> lock(callback_mutex_);
  on_trip_ = std::move(on_trip);
}

void GpioTactile::CallEstopCallback(int64_t steady_us) {
  std::lock_guard<std::mutex> lock(callback_mutex_);
  if (on_trip_) on_trip_(steady_us);
}

bool GpioTactile::Trip(int64_t now_us) {
  std::lock_guard<std::mutex> lock(mutex_);
  released_since_us_ = 0;
  if (state_.estop_engaged) return false;
  state_.estop_engaged = true;
  state_.estop_engaged_steady_us = now_us;
  return true;
}

void GpioTactile::ReadEstopLevel(int64_t now_us) {
  const int v = gpiod_line_get_value(estop_);
  // An unreadable line counts as engaged (fail safe).
  const bool engaged = v < 0 || v == options_.estop_engaged_level();
  if (engaged) {
    // (At construction no callback is set yet: the first control tick's poll stops the hand.)
    if (Trip(now_us)) CallEstopCallback(now_us);
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (!state_.estop_engaged) return;
  if (released_since_us_ == 0) released_since_us_ = now_us;
  if (now_us - released_since_us_ >= options_.estop_release_debounce_ms() * 1000) {
    state_.estop_engaged = false;
    released_since_us_ = 0;
  }
}

void GpioTactile::Run() {
  const int64_t period_us = static_cast<int64_t>(1e6 / options_.sample_rate_hz());
  int64_t next_us = clock::MonotonicUs();
  while (!stop_) {
    const int64_t now = clock::MonotonicUs();
    if (now >= next_us) {
      sim::TactileVector touch{};
      for (int i = 0; i < sim::kNumTactile; ++i) {
        const int v = gpiod_line_get_value(fsr_[i]);
        touch[i] = v >= 0 && (v == 1) != options_.fsr_active_low();
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        state_.touch = touch;
        ++state_.samples;
      }
      // A release being debounced is judged at every sample too.
      if (estop_ != nullptr) ReadEstopLevel(now);
      next_us += period_us;
      if (next_us < now) next_us = now + period_us;  // late: no burst of catch-up samples
    }
    // The edges are looked at after every sample too: a reader whose samples overrun the
    // period must not leave the e-stop and re-arm events waiting.
    pollfd fds[3];
    int n = 0;
    fds[n++] = {wake_fd_, POLLIN, 0};
    const int estop_at = estop_ ? n : -1;
    if (estop_) fds[n++] = {gpiod_line_event_get_fd(estop_), POLLIN, 0};
    const int rearm_at = rearm_ ? n : -1;
    if (rearm_) fds[n++] = {gpiod_line_event_get_fd(rearm_), POLLIN, 0};
    const int64_t wait_us = std::max<int64_t>(0, next_us - clock::MonotonicUs());
    timespec ts{static_cast<time_t>(wait_us / 1000000),
                static_cast<long>((wait_us % 1000000) * 1000)};
    if (ppoll(fds, static_cast<nfds_t>(n), &ts, nullptr) <= 0) continue;
    if (estop_at >= 0 && (fds[estop_at].revents & POLLIN)) {
      gpiod_line_event ev;
      while (gpiod_line_event_read_fd(fds[estop_at].fd, &ev) == 0) {
        // Every event is an engaging edge (the only direction requested): trip on the edge
        // itself, the level may already have bounced back.
        const int64_t now_us = clock::MonotonicUs();
        if (Trip(now_us)) CallEstopCallback(now_us);  // stop now, not at the next tick
        pollfd more{fds[estop_at].fd, POLLIN, 0};
        if (poll(&more, 1, 0) <= 0) break;
      }
      ReadEstopLevel(clock::MonotonicUs());
    }
    if (rearm_at >= 0 && (fds[rearm_at].revents & POLLIN)) {
      gpiod_line_event ev;
      while (gpiod_line_event_read_fd(fds[rearm_at].fd, &ev) == 0) {
        {  // a rising edge (the only direction requested)
          std::lock_guard<std::mutex> lock(mutex_);
          ++state_.rearm_presses;
        }
        pollfd more{fds[rearm_at].fd, POLLIN, 0};
        if (poll(&more, 1, 0) <= 0) break;
      }
    }
  }
}

}  // namespace aurora::hand
