#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "common/mesh/triangle_mesh.h"
#include "eval/episode_record.h"
#include "services/planner/planner_service.h"

namespace aurora::eval {

// Counterfactual rollouts in the in-process lockstep runner. At each planning step the
// planner's decision is held back; from the runner's loop (outside LCM's handler, whose
// recursive mutexes a forked child could not unlock) the whole single-threaded process —
// every service, the memq bus — is forked once per action; the child commands that action,
// runs one segment and reports the fused cloud's F@5 and coverage at the next planning
// instant (or the episode's end); the parent then commands the planner's own decision (or,
// for the oracle, the best actual gain). Deterministic: a child is the same lockstep
// episode from the same state. Each child gets a memq notify pipe of its own, so children
// never touch the parent's queue.
class Rollouts {
 public:
  // `truth`: the object's mesh (O frame at the first frame = the truth's frame with true
  // poses). `oracle`: take the action with the largest actual F@5 gain. `lcm_fd`: the memq
  // provider's notify fd (lcm::LCM::getFileno()).
  Rollouts(const mesh::TriangleMesh& truth, bool oracle, int lcm_fd, int parallel = 2);

  void Install(planner::PlannerService* planner);
  // Call from the runner's loop after every event (outside any handler): forks the held
  // step's rollouts and resolves it; in a child whose rollout is over, reports and exits.
  void Poll();

  const std::vector<StepRollout>& steps() const { return steps_; }
  // Whether this process is a rollout child (it must never return into the caller's code).
  bool in_child() const { return in_child_; }
  // Called by the runner when the child's loop ends without a next planning instant.
  [[noreturn]] void ChildGiveUp();

 private:
  std::optional<planner::Decision> OnDecision(const planner::PlanningInput& input,
                                              const planner::Decision& d);
  void RollOut();
  void OnEnd(const planner::PlanningInput& input);
  std::pair<double, double> F5AndCoverage(const std::vector<Eigen::Vector3f>& points) const;
  void ReplaceNotifyPipe();

  std::vector<Eigen::Vector3f> truth_samples_;
  bool oracle_;
  int lcm_fd_;
  int parallel_;
  bool in_child_ = false;
  int result_fd_ = -1;
  bool child_done_ = false;
  std::pair<double, double> child_result_{0, 0};
  planner::PlannerService* planner_ = nullptr;
  bool held_ = false;  // a decision waits for its rollouts
  std::vector<Eigen::Vector3f> held_points_;
  planner::Decision held_decision_;
  int held_step_ = 0;
  std::vector<StepRollout> steps_;
};

// Pearson correlation; NaN when either side is constant.
double Pearson(const std::array<double, 3>& a, const std::array<double, 3>& b);

}  // namespace aurora::eval
