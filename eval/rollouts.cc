#include "eval/rollouts.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "common/bus/memq_fork.h"
#include "common/mesh/surface_sampling.h"
#include "eval/metrics.h"

namespace aurora::eval {
namespace {

constexpr int kTruthSamples = 4000;
constexpr uint64_t kTruthSeed = 3;
constexpr int kChildGaveUp = 3;  // the exit status of a child that ran past the wall-clock limit

struct ChildResult {
  double f5 = 0, coverage = 0;
};

}  // namespace

double Pearson(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  double ma = 0, mb = 0;
  for (int i = 0; i < 3; ++i) {
    ma += a[i] / 3;
    mb += b[i] / 3;
  }
  double sab = 0, saa = 0, sbb = 0;
  for (int i = 0; i < 3; ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  if (saa < 1e-18 || sbb < 1e-18) return std::numeric_limits<double>::quiet_NaN();
  return sab / std::sqrt(saa * sbb);
}

Rollouts::Rollouts(const mesh::TriangleMesh& truth, bool oracle, int lcm_fd, int parallel)
    : truth_samples_(mesh::SampleSurface(truth, kTruthSamples, kTruthSeed)),
      oracle_(oracle),
      lcm_fd_(lcm_fd),
      parallel_(std::max(1, parallel)) {}

void Rollouts::Install(planner::PlannerService* planner) {
  planner_ = planner;
  planner->SetHooks([this](const planner::PlanningInput& in,
                           const planner::Decision& d) { return OnDecision(in, d); },
                    [this](const planner::PlanningInput& in) { OnEnd(in); });
}

std::pair<double, double> Rollouts::F5AndCoverage(
    const std::vector<Eigen::Vector3f>& points) const {
  if (points.empty()) return {0.0, 0.0};
  const FScore f = FScores(points, truth_samples_, {0.005})[0];
  return {f.f, f.recall};
}

void Rollouts::ReplaceNotifyPipe() {
  // The child's memq queue is its own copy; its notify pipe must be too.
  std::string why;
  if (!bus::GiveForkedChildItsOwnMemqPipe(lcm_fd_, &why)) {
    std::fprintf(stderr, "[rollouts] %s; rollout abandoned\n", why.c_str());
    _exit(4);
  }
}

void Rollouts::ChildGiveUp() { _exit(kChildGaveUp); }

void Rollouts::OnEnd(const planner::PlanningInput& input) {
  if (!in_child_ || child_done_) return;
  child_result_ = F5AndCoverage(input.points_O);
  child_done_ = true;
}

std::optional<planner::Decision> Rollouts::OnDecision(const planner::PlanningInput& input,
                                                      const planner::Decision& d) {
  if (in_child_) {  // the next planning instant: the rollout is over
    OnEnd(input);
    return std::nullopt;  // never commanded: the child exits at the next Poll()
  }
  // No cloud yet (the first action): nothing to compare, except for the oracle.
  if (input.points_O.empty() && !oracle_) return d;
  held_ = true;
  held_points_ = input.points_O;
  held_decision_ = d;
  held_step_ = input.step;
  return std::nullopt;
}

void Rollouts::Poll() {
  if (in_child_) {
    if (!child_done_) return;
    const ChildResult r{child_result_.first, child_result_.second};
    if (write(result_fd_, &r, sizeof(r)) != static_cast<ssize_t>(sizeof(r))) _exit(5);
    _exit(0);
  }
  if (held_) RollOut();
}

void Rollouts::RollOut() {
  held_ = false;
  const planner::Decision& d = held_decision_;
  StepRollout step;
  step.step = held_step_;
  std::tie(step.f5_before, step.coverage_before) = F5AndCoverage(held_points_);
  step.scores = d.scores;
  std::array<ChildResult, 3> results{};
  std::array<bool, 3> ok{};
  std::array<std::string, 3> why{};
  std::fflush(nullptr);  // nothing buffered may be written twice
  for (size_t first = 0; first < planner::kActions.size(); first += parallel_) {
    std::vector<std::pair<pid_t, int>> running;  // (pid, read fd) per action
    const size_t last = std::min(planner::kActions.size(), first + parallel_);
    for (size_t a = first; a < last; ++a) {
      int fds[2];
      if (pipe(fds) != 0) throw std::runtime_error("rollouts: pipe failed");
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error("rollouts: fork failed");
      if (pid == 0) {
        close(fds[0]);
        for (auto& [other_pid, other_fd] : running) close(other_fd);
        in_child_ = true;
        result_fd_ = fds[1];
        ReplaceNotifyPipe();
        planner::Decision forced = d;
        forced.action = planner::kActions[a];
        planner_->Resolve(forced);  // the child executes this action for one segment
        return;
      }
      close(fds[1]);
      running.emplace_back(pid, fds[0]);
    }
    for (size_t i = 0; i < running.size(); ++i) {
      const auto [pid, fd] = running[i];
      ChildResult r;
      const ssize_t n = read(fd, &r, sizeof(r));
      close(fd);
      int status = 0;
      waitpid(pid, &status, 0);
      const size_t a = first + i;
      ok[a] = n == static_cast<ssize_t>(sizeof(r)) && WIFEXITED(status) && WEXITSTATUS(status) == 0;
      if (ok[a]) results[a] = r;
      if (WIFSIGNALED(status)) {
        why[a] = "its child was killed by signal " + std::to_string(WTERMSIG(status));
      } else if (WIFEXITED(status) && WEXITSTATUS(status) == kChildGaveUp) {
        why[a] = "its child ran past the episode's wall-clock limit (--wall-limit-s)";
      } else if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
        why[a] = "its child exited with status " + std::to_string(WEXITSTATUS(status));
      } else if (!ok[a]) {
        why[a] = "its child sent " + std::to_string(n) + " of " + std::to_string(sizeof(r)) +
                 " bytes of its result";
      }
    }
  }
  for (size_t a = 0; a < 3; ++a) {
    if (!ok[a])
      throw std::runtime_error("rollouts: the rollout of action " + std::to_string(a) +
                               " at step " + std::to_string(step.step) + " failed: " + why[a]);
    step.f5_gain[a] = results[a].f5 - step.f5_before;
    step.coverage_gain[a] = results[a].coverage - step.coverage_before;
  }
  planner::Decision out = d;
  size_t best = 0;
  for (size_t a = 1; a < 3; ++a) {
    if (step.f5_gain[a] > step.f5_gain[best] + 1e-12 ||
        (std::abs(step.f5_gain[a] - step.f5_gain[best]) <= 1e-12 &&
         step.coverage_gain[a] > step.coverage_gain[best])) {
      best = a;
    }
  }
  if (oracle_) {
    out.action = planner::kActions[best];
    for (size_t a = 0; a < 3; ++a) out.scores[a] = static_cast<float>(step.f5_gain[a]);
    step.scores = out.scores;
  }
  step.chosen =
      static_cast<int>(std::find(planner::kActions.begin(), planner::kActions.end(), out.action) -
                       planner::kActions.begin());
  std::array<double, 3> scores{};
  for (size_t a = 0; a < 3; ++a) scores[a] = step.scores[a];
  step.corr = Pearson(scores, step.f5_gain);
  step.regret = step.f5_gain[best] - step.f5_gain[step.chosen];
  steps_.push_back(step);
  planner_->Resolve(out);
}

}  // namespace aurora::eval
