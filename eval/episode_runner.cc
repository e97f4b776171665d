#include "eval/episode_runner.h"

#include <lcm/lcm-cpp.hpp>
#include <memory>

#include "common/bus/service_host.h"
#include "common/clock/clock.h"
#include "common/sim/sim_scene.h"
#include "eval/rollouts.h"
#include "services/camera/camera_service.h"
#include "services/fusion/fusion_service.h"
#include "services/hand/hand_service.h"
#include "services/planner/planner_service.h"
#include "services/tracker/tracker_service.h"

namespace aurora::eval {

using bus::ServiceHost;

EpisodeRecord RunInProcess(const EpisodeSpec& spec, double wall_limit_s) {
  const std::string dir = spec.work_dir + "/config";
  WriteEpisodeConfigs(spec, dir, EpisodeMode::kInProcess);
  const mesh::ObjectModel truth = sim::LoadSimScene(dir + "/sim_scene.pbtxt").object;

  const double t0 = clock::MonotonicSeconds();
  lcm::LCM lcm("memq://");
  bus::EventLoop loop(&lcm);
  // Consumers before producers, as in procman/sim.pmd.
  bus::Bus probe(&lcm, bus::BusOptions{"runner", 5, 1000});
  EpisodeRecorder recorder;
  recorder.Attach(&probe);
  ServiceHost<tracker::TrackerService, config::TrackerOptions> tracker(&lcm, &loop, "tracker",
                                                                       dir + "/tracker.pbtxt");
  ServiceHost<fusion::FusionService, config::FusionOptions> fusion(&lcm, &loop, "fusion",
                                                                   dir + "/fusion.pbtxt");
  ServiceHost<planner::PlannerService, config::PlannerOptions> plan(&lcm, &loop, "planner",
                                                                    dir + "/planner.pbtxt");
  ServiceHost<camera::CameraService, config::CameraOptions> camera(&lcm, &loop, "camera",
                                                                   dir + "/camera.pbtxt");
  ServiceHost<hand::HandService, config::HandOptions> hand(&lcm, &loop, "hand",
                                                           dir + "/hand.pbtxt");
  std::unique_ptr<Rollouts> rollouts;
  if (spec.rollouts || spec.planner == "oracle") {
    rollouts = std::make_unique<Rollouts>(truth.mesh, spec.planner == "oracle", lcm.getFileno());
    rollouts->Install(&plan.service);
  }
  const bool finished = loop.RunUntil(
      [&] {
        if (rollouts) rollouts->Poll();
        return recorder.has_mesh();
      },
      wall_limit_s);
  if (rollouts && rollouts->in_child()) rollouts->ChildGiveUp();  // never back into the caller
  recorder.OnFrames(camera.status.CounterValue("frames_published"));
  EpisodeRecord r = recorder.Finish();
  r.finished = finished;
  r.wall_s = clock::MonotonicSeconds() - t0;
  r.truth = truth;
  if (rollouts) r.rollouts = rollouts->steps();
  return r;
}

}  // namespace aurora::eval
