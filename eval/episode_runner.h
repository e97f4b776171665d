#pragma once

#include "eval/episode_config.h"
#include "eval/episode_record.h"

namespace aurora::eval {

// One closed-loop episode with every service on one memq:// bus and one thread, in lockstep
// (the hand is the clock), true poses, from the configs WriteEpisodeConfigs writes into
// spec.work_dir/config. Deterministic for a spec. @throws config::ConfigError for a bad
// object or config.
EpisodeRecord RunInProcess(const EpisodeSpec& spec, double wall_limit_s = 300);

}  // namespace aurora::eval
