#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "common/sim/hand_model.h"

namespace aurora::planner {

// The executable actions, A = {-x, -y, +z} (DESIGN.md §1).
inline constexpr std::array<sim::Axis, 3> kActions = {sim::Axis::kNegX, sim::Axis::kNegY,
                                                      sim::Axis::kPosZ};

struct PlanningInput {
  int step = 0;  // 0 for the episode's first action
};

struct Decision {
  sim::Axis action = sim::Axis::kPosZ;
  std::array<float, 3> scores{};  // one per kActions entry
};

// A planning strategy behind one interface, chosen by name (--planner / `strategy`).
class Strategy {
 public:
  virtual ~Strategy() = default;
  virtual const std::string& name() const = 0;
  virtual Decision Plan(const PlanningInput& input) = 0;
};

// The non-active baselines: a fixed sequence of axes, repeated ("x", "y", "z": one axis;
// "fixed": Z-X-Y-Z-X). The chosen action scores 1, the others 0.
class ScheduleStrategy : public Strategy {
 public:
  ScheduleStrategy(std::string name, std::vector<sim::Axis> schedule);
  const std::string& name() const override { return name_; }
  Decision Plan(const PlanningInput& input) override;

 private:
  std::string name_;
  std::vector<sim::Axis> schedule_;
};

// The strategies built so far.
std::vector<std::string> StrategyNames();

// @throws std::invalid_argument naming the strategy and listing those available.
std::unique_ptr<Strategy> MakeStrategy(const std::string& name);

}  // namespace aurora::planner
