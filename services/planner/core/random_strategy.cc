#include "services/planner/core/random_strategy.h"

#include "common/sim/sim_scene.h"

namespace aurora::planner {

Decision RandomStrategy::Plan(const PlanningInput& input) {
  // The seed is mixed before the step joins it (with a plain seed + step, seed s at step k
  // would repeat seed s + 1 at step k - 1).
  const uint64_t draw =
      sim::SplitMix64(sim::SplitMix64(input.seed) ^ static_cast<uint64_t>(input.step));
  // The top 32 bits scaled to [0, 3) (multiply-shift: a bias of about 2^-32, no modulo).
  const auto pick = static_cast<size_t>(((draw >> 32) * kActions.size()) >> 32);
  Decision d;
  d.action = kActions[pick];
  for (size_t i = 0; i < kActions.size(); ++i) d.scores[i] = i == pick ? 1.0f : 0.0f;
  return d;
}

}  // namespace aurora::planner
