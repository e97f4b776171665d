#include "services/planner/strategy.h"

#include <stdexcept>

#include "services/planner/pb_nbv.h"
#include "services/planner/random_strategy.h"
#include "services/planner/volumetric_ig.h"

namespace aurora::planner {

ScheduleStrategy::ScheduleStrategy(std::string name, std::vector<sim::Axis> schedule)
    : name_(std::move(name)), schedule_(std::move(schedule)) {}

Decision ScheduleStrategy::Plan(const PlanningInput& input) {
  Decision d;
  d.action = schedule_[static_cast<size_t>(input.step) % schedule_.size()];
  for (size_t i = 0; i < kActions.size(); ++i) d.scores[i] = kActions[i] == d.action ? 1.0f : 0.0f;
  return d;
}

std::vector<std::string> StrategyNames() {
  return {"x", "y", "z", "fixed", "random", "volumetric-ig", "pb-nbv", "oracle"};
}

std::unique_ptr<Strategy> MakeStrategy(const std::string& name) {
  using sim::Axis;
  if (name == "x") return std::make_unique<ScheduleStrategy>(name, std::vector{Axis::kNegX});
  if (name == "y") return std::make_unique<ScheduleStrategy>(name, std::vector{Axis::kNegY});
  if (name == "z") return std::make_unique<ScheduleStrategy>(name, std::vector{Axis::kPosZ});
  // The oracle's choice is made by the in-process runner's rollouts (eval/rollouts.h), which
  // replace this placeholder's decision; the planner service refuses it anywhere else.
  if (name == "oracle") return std::make_unique<ScheduleStrategy>(name, std::vector{Axis::kPosZ});
  if (name == "fixed") {
    return std::make_unique<ScheduleStrategy>(
        name, std::vector{Axis::kPosZ, Axis::kNegX, Axis::kNegY, Axis::kPosZ, Axis::kNegX});
  }
  if (name == "random") return std::make_unique<RandomStrategy>();
  if (name == "volumetric-ig") return std::make_unique<VolumetricIgStrategy>();
  if (name == "pb-nbv") return std::make_unique<PbNbvStrategy>();
  std::string known;
  for (const std::string& n : StrategyNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown planner strategy '" + name + "' (built so far: " + known +
                              "; ray-gpis and the active baselines come with the planner issue)");
}

}  // namespace aurora::planner
