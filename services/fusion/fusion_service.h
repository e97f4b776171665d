#pragma once

#include "aurora/keyframe_t.hpp"
#include "common/bus/service_context.h"
#include "services/fusion/proto/fusion_options.pb.h"

namespace aurora::fusion {

// The fusion service: receives keyframes on AURORA_KEYFRAME. Integration into the fused
// cloud (AURORA_FUSED_CLOUD) and mesh extraction are not built yet: it counts keyframes.
class FusionService {
 public:
  FusionService(const config::FusionOptions& options, const bus::ServiceContext& context);

 private:
  const config::FusionOptions options_;
  bus::ServiceContext context_;
  int64_t& keyframes_received_;
};

}  // namespace aurora::fusion
