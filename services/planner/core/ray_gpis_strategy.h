#pragma once

#include <string>

#include "services/planner/core/ray_gpis.h"
#include "services/planner/core/strategy.h"
#include "services/planner/proto/planner_options.pb.h"

namespace aurora::planner {

// Ray-GPIS (paper §3.2): u* from the fused cloud, mapped to an action by Appendix C
// (action_score PAPER) or by the swept U eta (SWEEP). The episode's first action is +z, as in
// the paper; a cloud that gives no candidate direction (empty, degenerate, no hit) falls back
// to +z with zero scores.
//
// Diagnostics: gp_update_ms covers P_t to U (KD-tree, rays and anchors, GP fit and
// receptive-field variance), scoring_ms the novelty and the arg max, action_mapping_ms the
// mapping; the U statistics are over the candidate (not excluded) directions.
class RayGpisStrategy : public Strategy {
 public:
  RayGpisStrategy(std::string name, const config::RayGpisOptions& options);
  const std::string& name() const override { return name_; }
  Decision Plan(const PlanningInput& input) override;

 private:
  const std::string name_;
  const RayGpis ray_gpis_;
};

}  // namespace aurora::planner
