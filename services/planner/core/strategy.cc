#include "services/planner/core/strategy.h"

#include <stdexcept>

#include "services/planner/core/pb_nbv.h"
#include "services/planner/core/random_strategy.h"
#include "services/planner/core/volumetric_ig.h"
#include "services/planner/core/ray_gpis_strategy.h"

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
  return {"x", "y", "z", "fixed", "random", "volumetric-ig", "pb-nbv", "ray-gpis",
          "ray-gpis-no-interp", "ray-gpis-no-rf", "ray-gpis-no-novelty", "oracle"};
}

std::unique_ptr<Strategy> MakeStrategy(const std::string& name,
                                       const config::PlannerOptions& options) {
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
  // Ray-GPIS and its ablations (Table 2(b)).
  if (name == "ray-gpis" || name == "ray-gpis-no-interp" || name == "ray-gpis-no-rf" ||
      name == "ray-gpis-no-novelty") {
    config::RayGpisOptions o = options.ray_gpis();
    if (name == "ray-gpis-no-interp") o.set_miss_interpolation(false);
    if (name == "ray-gpis-no-rf") o.set_receptive_field(false);
    if (name == "ray-gpis-no-novelty") o.set_novelty(false);
    return std::make_unique<RayGpisStrategy>(name, o);
  }
  std::string known;
  for (const std::string& n : StrategyNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown planner strategy '" + name + "' (built so far: " + known + ")");
}

}  // namespace aurora::planner
