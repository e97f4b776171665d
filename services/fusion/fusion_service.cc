#include "services/fusion/fusion_service.h"

#include "common/bus/channels.h"

namespace aurora::fusion {

FusionService::FusionService(const config::FusionOptions& options,
                             const bus::ServiceContext& context)
    : options_(options),
      context_(context),
      keyframes_received_(context.status->Counter("keyframes_received")) {
  context_.bus->Subscribe<aurora::keyframe_t>(
      channels::kKeyframe, [this](const aurora::keyframe_t&) { ++keyframes_received_; });
}

}  // namespace aurora::fusion
