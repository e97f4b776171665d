#pragma once

#include <string>

#include "services/planner/core/strategy.h"

namespace aurora::planner {

// The uninformed baseline: a uniformly random action at every step. The draw depends only
// on (PlanningInput::seed, step), so an episode's sequence is fixed by its seed whatever
// happens between steps. The chosen action scores 1, the others 0.
class RandomStrategy : public Strategy {
 public:
  const std::string& name() const override { return name_; }
  Decision Plan(const PlanningInput& input) override;

 private:
  std::string name_ = "random";
};

}  // namespace aurora::planner
