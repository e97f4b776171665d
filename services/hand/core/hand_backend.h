#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>

#include "common/sim/hand_model.h"
#include "services/hand/proto/hand_options.pb.h"

namespace aurora::hand {

// What a backend reports at each control tick.
struct HandReading {
  sim::JointVector joint_position_rad{};
  sim::TactileVector tactile{};
  sim::Axis axis = sim::Axis::kStop;  // of the current or last segment; kStop after Stop()
  bool rotating = false;              // a segment is running
  double segment_progress = 0;        // 0..1
  bool segment_done = false;          // the last segment ran its full duration
  bool has_truth = false;             // sim only
  Eigen::Isometry3d X_WO_true = Eigen::Isometry3d::Identity();
  std::string fault;  // "" while healthy; otherwise the hand goes to FAULT
};

// The hand's motion and sensing behind the service and its safety layer: the sim now, the
// LEAP (Dynamixel) and Allegro-style (SocketCAN) hands later. Called on the service's loop
// only; the safety layer has already judged every call.
class HandBackend {
 public:
  virtual ~HandBackend() = default;

  virtual const char* name() const = 0;  // hand_state_t.backend: "sim", "leap", "allegro"
  // Rotates the object about `axis` (not kStop) for `duration_s`, replacing any segment.
  virtual void StartSegment(sim::Axis axis, double duration_s) = 0;
  // Ends the motion now and holds the object.
  virtual void Stop() = 0;
  // Advances by one control period `dt_s` (sim: the model; hardware: command and read).
  virtual void Step(double dt_s) = 0;
  virtual const HandReading& reading() const = 0;
};

// The backend named by options.backend(). `config_path`: the hand's config file, for paths
// written in it. @throws config::ConfigError for a bad scene file or object.
std::unique_ptr<HandBackend> MakeHandBackend(const config::HandOptions& options,
                                             const std::string& config_path);

}  // namespace aurora::hand
