#include "services/tracker/tracker_service.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "common/bus/allocator_tuning.h"
#include "common/bus/channels.h"
#include "common/clock/clock.h"
#include "common/config/config_loader.h"
#include "common/config/state_file.h"
#include "common/geometry/angles.h"
#include "common/sim/sim_scene.h"
#include "common/wire/image_wire.h"
#include "common/wire/pose_wire.h"

namespace aurora::tracker {
namespace {

static_assert(static_cast<int8_t>(PoseSourceKind::kTrue) ==
              aurora::object_pose_t::POSE_SOURCE_TRUE);
static_assert(static_cast<int8_t>(PoseSourceKind::kTrueNoise) ==
              aurora::object_pose_t::POSE_SOURCE_TRUE_NOISE);
static_assert(static_cast<int8_t>(PoseSourceKind::kTracker) ==
              aurora::object_pose_t::POSE_SOURCE_TRACKER);

int BytesPerPixel(int8_t format) {
  switch (format) {
    case aurora::image_t::PIXEL_FORMAT_RGB8:
    case aurora::image_t::PIXEL_FORMAT_BGR8:
      return 3;
    case aurora::image_t::PIXEL_FORMAT_GRAY8:
    case aurora::image_t::PIXEL_FORMAT_MASK_U8:
      return 1;
    case aurora::image_t::PIXEL_FORMAT_DEPTH_U16_MM:
      return 2;
    default:
      return 0;
  }
}

std::string CheckImage(const aurora::image_t& img, const char* name) {
  if (img.width_px <= 0 || img.height_px <= 0) return std::string(name) + ": empty image";
  const int bpp = BytesPerPixel(img.pixel_format);
  if (bpp == 0) {
    return std::string(name) + ": unknown pixel format " + std::to_string(img.pixel_format);
  }
  if (img.compression == aurora::image_t::COMPRESSION_NONE &&
      (img.row_stride_bytes < img.width_px * bpp ||
       static_cast<int64_t>(img.size_bytes) !=
           static_cast<int64_t>(img.row_stride_bytes) * img.height_px)) {
    return std::string(name) + ": " + std::to_string(img.size_bytes) + " bytes do not hold " +
           std::to_string(img.width_px) + "x" + std::to_string(img.height_px) + " pixels";
  }
  return "";
}

// Hand states kept to pair with frames: the camera renders a tick's state, and in real
// time frames lag the hand by a few of its (100 Hz) states.
constexpr size_t kHandStatesKept = 64;

}  // namespace

std::string CheckFrame(const aurora::rgbd_frame_t& frame) {
  std::string why = CheckImage(frame.color, "color");
  if (why.empty()) why = CheckImage(frame.depth, "depth");
  if (why.empty() && frame.mask_true.width_px > 0) why = CheckImage(frame.mask_true, "mask_true");
  return why;
}

TrackerService::TrackerService(const config::TrackerOptions& options,
                               const bus::ServiceContext& context)
    : options_(options),
      context_(context),
      rig_(config::LoadRig(
          config::ResolveConfigPath(context.config_path, options.rig_calibration_file()))),
      pose_source_(MakePoseSource(options)),
      keyframe_filter_(options.keyframe_filter()),
      restored_(context.status->Counter("restored_from_checkpoint")),
      keyframes_restored_(context.status->Counter("keyframes_restored")),
      episodes_started_(context.status->Counter("episodes_started")),
      keyframes_(context.status->Counter("keyframes")),
      frames_received_(context.status->Counter("frames_received")),
      frames_missing_(context.status->Counter("frames_missing")),
      frames_out_of_order_(context.status->Counter("frames_out_of_order")),
      source_restarts_(context.status->Counter("source_restarts")),
      frames_invalid_(context.status->Counter("frames_invalid")),
      keyframes_resent_(context.status->Counter("keyframes_resent")),
      keyframe_requests_unanswerable_(context.status->Counter("keyframe_ids_not_in_pool")),
      mask_iou_frames_(context.status->Counter("mask_iou_true_frames")),
      mask_iou_median_permille_(context.status->Counter("mask_iou_true_median_permille")),
      mask_iou_p5_permille_(context.status->Counter("mask_iou_true_p5_permille")),
      frames_without_hand_state_(context.status->Counter("frames_without_hand_state")),
      hand_state_tick_mismatches_(context.status->Counter("hand_state_tick_mismatches")),
      frames_lost_(context.status->Counter("frames_lost")),
      relocalisations_(context.status->Counter("relocalisations")),
      tracker_pool_keyframes_(context.status->Counter("tracker_pool_keyframes_added")),
      tracker_pool_optimisations_(context.status->Counter("tracker_pool_optimisations")),
      relocalisations_refused_(context.status->Counter("relocalisations_refused")) {
  mask_iou_median_permille_ = -1;
  mask_iou_p5_permille_ = -1;
  if (const std::string dir = config::RunDir(); !dir.empty()) {
    state_path_ = dir + "/tracker_state.pbtxt";
    keyframe_dir_ = dir + "/tracker_keyframes";
    std::error_code ec;
    std::filesystem::create_directories(keyframe_dir_, ec);
    if (ec) {
      throw config::ConfigError(keyframe_dir_ +
                                " ($AURORA_RUN_DIR): cannot create the folder "
                                "of the tracker's keyframes: " +
                                ec.message());
    }
    config::TrackerCheckpoint c;
    std::string error;
    if (config::LoadStateText(state_path_, &c, &error)) {
      checkpoint_ = c;
    } else if (!error.empty()) {
      context_.status->ReportError(error + "; starting afresh");
    }
  }
  if (!options_.trace_file().empty()) {
    trace_.open(options_.trace_file());
    if (!trace_) {
      throw config::ConfigError("tracker: trace_file " + options_.trace_file() +
                                ": cannot be written");
    }
    trace_ << "seq,status,lost_reason,mask_px,mask_iou,components,kept_components,bridged,hand_px,"
              "matches,inliers,residual_mm,rot_err_deg,trans_err_mm,keyframe,view_agreement\n";
  }
  if (options_.mask_source() == config::TrackerOptions::SEGMENTATION) {
    const sim::SimScene scene = sim::LoadSimScene(config::ResolveConfigPath(
        context.config_path, options_.segmentation().hand_sim_scene_file()));
    hand_model_ = std::make_unique<sim::HandModel>(scene.object_radius_m);
    segmentation_ = std::make_unique<Segmentation>(options_.segmentation(), rig_.camera, rig_.X_WC,
                                                   hand_model_.get());
    context_.bus->Subscribe<aurora::hand_state_t>(
        channels::kHandState, [this](const aurora::hand_state_t& s) { OnHandState(s); });
  }
  context_.bus->Subscribe<aurora::rgbd_frame_t>(
      channels::kRgbd, [this](const aurora::rgbd_frame_t& f) { OnFrame(f); });
  context_.bus->Subscribe<aurora::keyframe_request_t>(
      channels::kKeyframeRequest,
      [this](const aurora::keyframe_request_t& r) { OnKeyframeRequest(r); });
  context_.bus->Subscribe<aurora::episode_control_t>(
      channels::kEpisode, [this](const aurora::episode_control_t& c) { OnEpisode(c); });
}

void TrackerService::OnEpisode(const aurora::episode_control_t& control) {
  if (control.command != aurora::episode_control_t::COMMAND_START) return;
  if (!control.episode_id.empty() && control.episode_id == episode_id_) return;  // a repeat
  episode_id_ = control.episode_id;
  // The new episode begins with the first frame at or after its start (frames already on
  // their way belong to the one that ended).
  reset_at_utime_ = control.utime;
}

void TrackerService::ResetEpisode() {
  ++episodes_started_;
  checkpoint_.reset();
  keyframe_filter_.Reset();
  pool_.clear();
  RemoveKeyframeFiles();
  segment_end_keyframed_seq_ = -1;
  keyframes_ = 0;
  pose_source_->Reset();
  if (segmentation_) segmentation_->Reset();
  X_OtrueO_.reset();
  SaveCheckpoint(-1);
  // The last episode's pool and frames are gone: RSS follows this episode, not the session's
  // largest (a backlog of frames under load raised the heap's high water for good).
  bus::ReturnFreeMemory();
}

std::string TrackerService::KeyframePath(int32_t id) const {
  return keyframe_dir_ + "/" + std::to_string(id) + ".lcm";
}

void TrackerService::RemoveKeyframeFiles() {
  if (keyframe_dir_.empty()) return;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(keyframe_dir_, ec)) {
    std::error_code ignored;
    std::filesystem::remove(entry.path(), ignored);
  }
}

void TrackerService::MaybeRestore(int64_t frame_seq) {
  const config::TrackerCheckpoint c = *checkpoint_;
  checkpoint_.reset();
  if (c.keyframes() <= 0 || frame_seq <= c.last_frame_seq()) {
    if (c.keyframes() > 0) {
      std::fprintf(stderr,
                   "tracker: checkpoint %s is not this camera stream's (frame %lld, checkpoint "
                   "at frame %lld): a new episode\n",
                   state_path_.c_str(), static_cast<long long>(frame_seq),
                   static_cast<long long>(c.last_frame_seq()));
    }
    RemoveKeyframeFiles();
    return;
  }
  KeyframeFilter::State f;
  f.keyframes = c.keyframes();
  f.max_area_px = c.max_area_px();
  if (c.last_keyframe_p_m_size() == 3 && c.last_keyframe_q_wxyz_size() == 4) {
    Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
    X_CO.translation() =
        Eigen::Vector3d(c.last_keyframe_p_m(0), c.last_keyframe_p_m(1), c.last_keyframe_p_m(2));
    X_CO.linear() = Eigen::Quaterniond(c.last_keyframe_q_wxyz(0), c.last_keyframe_q_wxyz(1),
                                       c.last_keyframe_q_wxyz(2), c.last_keyframe_q_wxyz(3))
                        .normalized()
                        .toRotationMatrix();
    f.last_keyframe = X_CO;
  }
  keyframe_filter_.Restore(f);
  segment_end_keyframed_seq_ = c.segment_end_keyframed_seq();
  keyframes_ = c.keyframes();
  // The pool: the last keyframe_pool_size keyframes, as written.
  const int32_t first = std::max(0, c.keyframes() - options_.keyframe_pool_size());
  int32_t unreadable = 0;
  for (int32_t id = first; id < c.keyframes(); ++id) {
    const std::optional<std::string> bytes = config::ReadWholeFile(KeyframePath(id));
    aurora::keyframe_t kf;
    if (!bytes ||
        !bus::DecodeMessage(bytes->data(), static_cast<int>(bytes->size()), &kf).empty() ||
        kf.keyframe_id != id) {
      ++unreadable;
      continue;
    }
    pool_[id] = std::move(kf);
    ++keyframes_restored_;
  }
  if (unreadable > 0) {
    context_.status->ReportError(keyframe_dir_ + ": " + std::to_string(unreadable) +
                                 " keyframes missing or unreadable after the restart");
  }
  ++restored_;
  std::fprintf(stderr,
               "tracker: carrying on from %s: %d keyframes, %zu back in the pool, first frame "
               "%lld\n",
               state_path_.c_str(), c.keyframes(), pool_.size(), static_cast<long long>(frame_seq));
}

void TrackerService::SaveKeyframe(const aurora::keyframe_t& kf) {
  if (keyframe_dir_.empty() || options_.keyframe_pool_size() <= 0) return;
  std::string bytes(static_cast<size_t>(kf.getEncodedSize()), '\0');
  kf.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  std::string error;
  if (!config::WriteFileAtomically(KeyframePath(kf.keyframe_id), bytes, &error)) {
    context_.status->ReportError(error + " (the tracker's keyframe on disk)");
  }
}

void TrackerService::SaveCheckpoint(int64_t last_frame_seq) {
  if (state_path_.empty()) return;
  const KeyframeFilter::State f = keyframe_filter_.Save();
  config::TrackerCheckpoint c;
  c.set_keyframes(f.keyframes);
  c.set_max_area_px(f.max_area_px);
  if (f.last_keyframe) {
    const Eigen::Vector3d p = f.last_keyframe->translation();
    const Eigen::Quaterniond q(f.last_keyframe->rotation());
    for (int k = 0; k < 3; ++k) c.add_last_keyframe_p_m(p[k]);
    c.add_last_keyframe_q_wxyz(q.w());
    c.add_last_keyframe_q_wxyz(q.x());
    c.add_last_keyframe_q_wxyz(q.y());
    c.add_last_keyframe_q_wxyz(q.z());
  }
  c.set_segment_end_keyframed_seq(segment_end_keyframed_seq_);
  c.set_last_frame_seq(last_frame_seq);
  c.set_written_utime(clock::WallClockUtime());
  std::string error;
  if (!config::SaveStateText(state_path_, c, &error)) {
    context_.status->ReportError(error + " (the tracker checkpoint)");
  }
}

TrackerService::~TrackerService() {
  if (mask_iou_frames_ > 0) {
    std::fprintf(stderr,
                 "[tracker] mask (%s) IoU against the truth over %lld frames: median %.3f, "
                 "5th percentile %.3f\n",
                 config::TrackerOptions::MaskSource_Name(options_.mask_source()).c_str(),
                 static_cast<long long>(mask_iou_frames_), 1e-3 * IoUQuantilePermille(0.5),
                 1e-3 * IoUQuantilePermille(0.05));
  }
}

void TrackerService::OnHandState(const aurora::hand_state_t& state) {
  HandJoints h;
  h.utime = state.utime;
  h.tick = state.tick;
  h.command_seq = state.command_seq;
  h.segment_done = state.segment_done;
  for (int j = 0; j < sim::kNumJoints; ++j) h.q[j] = state.joint_position_rad[j];
  hand_states_.push_back(h);
  while (hand_states_.size() > kHandStatesKept) hand_states_.pop_front();
}

const TrackerService::HandJoints* TrackerService::HandStateFor(
    const aurora::rgbd_frame_t& frame) const {
  if (hand_states_.empty()) return nullptr;
  const HandJoints* best = &hand_states_.back();
  for (const HandJoints& h : hand_states_) {
    if (frame.tick >= 0 ? h.tick == frame.tick
                        : std::abs(h.utime - frame.utime) < std::abs(best->utime - frame.utime)) {
      best = &h;
    }
  }
  return best;
}

sim::JointVector TrackerService::JointsFor(const aurora::rgbd_frame_t& frame,
                                           const HandJoints* best) {
  if (best == nullptr) {
    // No state heard yet: the fingers are taken to be in the grasp pose.
    ++frames_without_hand_state_;
    return hand_model_->HoldJoints();
  }
  if (frame.tick >= 0 && best->tick != frame.tick) ++hand_state_tick_mismatches_;
  return best->q;
}

bool TrackerService::AtSegmentEnd(const HandJoints* h) const {
  return h != nullptr && h->segment_done && h->command_seq >= 0 &&
         h->command_seq != segment_end_keyframed_seq_;
}

std::optional<image::Mask8> TrackerService::FrameMask(
    const aurora::rgbd_frame_t& frame, const HandJoints* hand, const image::Depth16& depth,
    const std::optional<image::Mask8>& mask_true) {
  removed_ = image::Mask8{};
  if (options_.mask_source() != config::TrackerOptions::SEGMENTATION) return mask_true;
  return segmentation_->Segment(depth, JointsFor(frame, hand), &segmentation_stats_, &removed_);
}

void TrackerService::Trace(const aurora::object_pose_t& pose) {
  const TrackResult* track = pose_source_->last_result();
  if (!trace_.is_open()) return;
  double rot_deg = -1, trans_mm = -1;
  const bool refused = track != nullptr && track->view_refused;
  if (pose.has_truth && (pose.status != aurora::object_pose_t::STATUS_LOST || refused) &&
      (X_OtrueO_ || !refused)) {
    // A pose the view check refused: its error (the frame is lost).
    const Eigen::Isometry3d X_CO = refused ? track->X_CO_refused : wire::FromLcm(pose.X_CO);
    const Eigen::Isometry3d X_CO_true = wire::FromLcm(pose.X_CO_true);
    if (!X_OtrueO_) X_OtrueO_ = X_CO_true.inverse() * X_CO;
    const Eigen::Isometry3d E = X_CO_true.inverse() * X_CO * X_OtrueO_->inverse();
    rot_deg = geometry::RadToDeg(Eigen::AngleAxisd(E.linear()).angle());
    trans_mm = 1e3 * E.translation().norm();
  }
  const SegmentationStats& s = segmentation_stats_;
  char line[256];
  std::snprintf(line, sizeof line, "%lld,%d,%d,%d,%.3f,%d,%d,%d,%d,%d,%d,%.2f,%.3f,%.2f,%d,%.3f\n",
                static_cast<long long>(pose.frame_seq), pose.status, pose.lost_reason,
                pose.visible_area_px, pose.mask_iou_true, s.components, s.kept_components,
                s.bridged_components, s.hand_px, pose.tracker_matches, pose.tracker_inliers,
                pose.tracker_residual_mm, rot_deg, trans_mm, pose.is_keyframe ? 1 : 0,
                track != nullptr ? track->view_agreement : -1.0);
  trace_ << line << std::flush;
}

void TrackerService::ObserveIoU(double iou) {
  const auto bin = static_cast<size_t>(std::lround(std::clamp(iou, 0.0, 1.0) * 1000));
  ++iou_histogram_[bin];
  ++mask_iou_frames_;
  mask_iou_median_permille_ = IoUQuantilePermille(0.5);
  mask_iou_p5_permille_ = IoUQuantilePermille(0.05);
}

int64_t TrackerService::IoUQuantilePermille(double p) const {
  if (mask_iou_frames_ == 0) return -1;
  // The smallest IoU with at least a share p of the frames at or below it.
  const auto rank = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(p * mask_iou_frames_)));
  int64_t seen = 0;
  for (size_t b = 0; b < iou_histogram_.size(); ++b) {
    seen += iou_histogram_[b];
    if (seen >= rank) return static_cast<int64_t>(b);
  }
  return 1000;
}

void TrackerService::OnKeyframeRequest(const aurora::keyframe_request_t& request) {
  for (const int32_t id : request.keyframe_id) {
    const auto it = pool_.find(id);
    if (it == pool_.end()) {
      ++keyframe_requests_unanswerable_;
      continue;
    }
    context_.bus->Publish(channels::kKeyframe, it->second);
    ++keyframes_resent_;
  }
}

void TrackerService::OnFrame(const aurora::rgbd_frame_t& frame) {
  const double t0 = clock::MonotonicSeconds();
  if (checkpoint_) MaybeRestore(frame.seq);
  if (reset_at_utime_ && frame.utime >= *reset_at_utime_) {
    reset_at_utime_.reset();
    ResetEpisode();
  }
  sequence_.Observe(frame.seq);
  frames_received_ = sequence_.received();
  frames_missing_ = sequence_.missing();
  frames_out_of_order_ = sequence_.out_of_order();
  source_restarts_ = sequence_.restarts();
  if (segmentation_ && sequence_.restarts() != restarts_seen_) segmentation_->Reset();
  if (sequence_.restarts() != restarts_seen_) pose_source_->Reset();
  restarts_seen_ = sequence_.restarts();

  const std::string why = CheckFrame(frame);
  if (!why.empty()) {
    ++frames_invalid_;
    context_.status->ReportError("frame " + std::to_string(frame.seq) + " refused: " + why);
    return;
  }

  aurora::object_pose_t pose{};
  pose.utime = frame.utime;
  pose.frame_seq = frame.seq;
  pose.pose_source = static_cast<int8_t>(pose_source_->kind());
  pose.keyframe_id = -1;
  pose.X_CO = wire::ToLcm(Eigen::Isometry3d::Identity(), frame.utime);

  pose.mask_iou_true = -1;
  pose.has_truth = frame.has_truth;
  pose.X_CO_true = frame.has_truth ? frame.X_CO_true : pose.X_CO;

  // The hand state that goes with the frame, looked up once (no state arrives during OnFrame).
  const HandJoints* hand = HandStateFor(frame);
  // The depth is decoded once, when the segmentation or the pose source needs it, else for a
  // keyframe only.
  image::Depth16 depth;
  bool have_depth = false;
  std::optional<image::Mask8> mask_true;
  if (frame.mask_true.width_px > 0) mask_true = wire::DecodeMask(frame.mask_true);
  std::optional<image::Mask8> mask;
  try {
    if (segmentation_ || pose_source_->NeedsImages()) {
      depth = wire::DecodeDepth(frame.depth);
      have_depth = true;
    }
    mask = FrameMask(frame, hand, depth, mask_true);
    if (mask && mask_true) {
      pose.mask_iou_true = static_cast<float>(MaskIoU(*mask, *mask_true));
      ObserveIoU(pose.mask_iou_true);
    }
  } catch (const image::ImageError& e) {
    ++frames_invalid_;
    context_.status->ReportError("frame " + std::to_string(frame.seq) + " refused: " + e.what());
    return;
  }
  if (mask) {
    pose.visible_area_px = static_cast<int32_t>(
        std::count_if(mask->data.begin(), mask->data.end(), [](uint8_t m) { return m != 0; }));
  }
  PoseInput input;
  input.utime = frame.utime;
  input.seq = frame.seq;
  if (frame.has_truth) input.X_CO_true = wire::FromLcm(frame.X_CO_true);
  image::Rgb8 color;
  std::optional<Eigen::Isometry3d> X_CO;
  try {
    if (pose_source_->NeedsImages()) {
      // The CAD-free tracker: colour and depth share the depth intrinsics (registered).
      if (!wire::SameCamera(frame.color_intrinsics, frame.depth_intrinsics)) {
        throw image::ImageError("colour is not registered to depth (intrinsics differ)");
      }
      color = wire::DecodeRgb(frame.color);
      input.color = &color;
      input.depth = &depth;
      input.mask = mask ? &*mask : nullptr;
      input.removed = removed_.data.empty() ? nullptr : &removed_;
      input.camera = wire::FromLcm(frame.depth_intrinsics);
    }
    X_CO = pose_source_->Estimate(input);
  } catch (const image::ImageError& e) {
    ++frames_invalid_;
    context_.status->ReportError("frame " + std::to_string(frame.seq) + " refused: " + e.what());
    return;
  }
  pose.lost_reason = aurora::object_pose_t::LOST_NONE;
  const TrackResult* track = pose_source_->last_result();
  if (track != nullptr) {
    pose.tracker_matches = track->matches;
    pose.tracker_inliers = track->inliers;
    pose.tracker_residual_mm = static_cast<float>(1e3 * track->residual_rms_m);
    pose.tracker_pool_keyframes = track->pool_keyframes;
    pose.lost_reason = static_cast<int8_t>(track->lost_reason);
    const FeatureTrackerStats& st = *pose_source_->tracker_stats();
    frames_lost_ = st.frames_lost;
    relocalisations_ = st.relocalisations;
    tracker_pool_keyframes_ = st.pool_keyframes_added;
    tracker_pool_optimisations_ = st.pool_optimisations;
    relocalisations_refused_ = st.relocalisations_refused;
  }
  if (!X_CO) {
    pose.status = aurora::object_pose_t::STATUS_LOST;
    if (track == nullptr) pose.lost_reason = aurora::object_pose_t::LOST_NO_POSE;
  } else {
    pose.status = track != nullptr && track->status == TrackStatus::kRecovered
                      ? aurora::object_pose_t::STATUS_RECOVERED
                      : aurora::object_pose_t::STATUS_TRACKING;
    wire::ToLcm(*X_CO, frame.utime, &pose.X_CO);
    const bool segment_end = AtSegmentEnd(hand);
    const KeyframeDecision d =
        keyframe_filter_.Observe(*X_CO, pose.visible_area_px, frame.utime, segment_end);
    // Marked once it is keyframed or there is nothing new to see; a blurred or hidden frame
    // leaves it for the next one.
    if (segment_end && (d.is_keyframe || !d.moved_at_segment_end)) {
      segment_end_keyframed_seq_ = hand->command_seq;
    }
    pose.visible_area_fraction = static_cast<float>(d.visible_area_fraction);
    pose.pose_update_rad = static_cast<float>(d.delta_theta_rad);
    pose.pose_update_m = static_cast<float>(d.delta_p_m);
    pose.pose_update_norm = static_cast<float>(d.pose_update);
    pose.is_keyframe = d.is_keyframe;
    if (d.is_keyframe) {
      pose.keyframe_id = keyframe_filter_.keyframes() - 1;
      if (!have_depth) depth = wire::DecodeDepth(frame.depth);
      aurora::keyframe_t kf =
          MakeKeyframe(frame, depth, mask ? &*mask : nullptr, *X_CO, rig_.X_WC, pose.keyframe_id);
      // On disk first: a kill after the publication loses nothing fusion may ask for.
      SaveKeyframe(kf);
      SaveCheckpoint(frame.seq);
      context_.bus->Publish(channels::kKeyframe, kf);
      ++keyframes_;
      if (options_.keyframe_pool_size() > 0) {
        pool_[pose.keyframe_id] = std::move(kf);
        while (pool_.size() > static_cast<size_t>(options_.keyframe_pool_size())) {
          if (!keyframe_dir_.empty()) {
            std::error_code ignored;
            std::filesystem::remove(KeyframePath(pool_.begin()->first), ignored);
          }
          pool_.erase(pool_.begin());
        }
      }
    }
  }
  pose.num_keyframes = keyframe_filter_.keyframes();
  pose.processing_ms = static_cast<float>(1e3 * (clock::MonotonicSeconds() - t0));
  Trace(pose);
  context_.bus->Publish(channels::kObjectPose, pose);
}

namespace {

// The depth off the mask within kSceneMarginPx of the mask's box (0 elsewhere and on it).
constexpr int kSceneMarginPx = 64;
image::Depth16 SceneDepthNearMask(const image::Depth16& depth, const image::Mask8& mask) {
  int u0 = depth.width, v0 = depth.height, u1 = -1, v1 = -1;
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      if (mask.data[static_cast<size_t>(v) * depth.width + u] == 0) continue;
      u0 = std::min(u0, u);
      v0 = std::min(v0, v);
      u1 = std::max(u1, u);
      v1 = std::max(v1, v);
    }
  }
  image::Depth16 out;
  out.width = depth.width;
  out.height = depth.height;
  out.data.assign(depth.data.size(), 0);
  if (u1 < 0) return out;
  for (int v = std::max(0, v0 - kSceneMarginPx);
       v <= std::min(depth.height - 1, v1 + kSceneMarginPx); ++v) {
    for (int u = std::max(0, u0 - kSceneMarginPx);
         u <= std::min(depth.width - 1, u1 + kSceneMarginPx); ++u) {
      const size_t i = static_cast<size_t>(v) * depth.width + u;
      if (mask.data[i] == 0) out.data[i] = depth.data[i];
    }
  }
  return out;
}

}  // namespace

aurora::keyframe_t MakeKeyframe(const aurora::rgbd_frame_t& frame,
                                const image::Depth16& frame_depth, const image::Mask8* mask,
                                const Eigen::Isometry3d& X_CO, const Eigen::Isometry3d& X_WC,
                                int32_t keyframe_id) {
  aurora::keyframe_t kf;
  kf.utime = frame.utime;
  kf.frame_seq = frame.seq;
  kf.keyframe_id = keyframe_id;
  wire::ToLcm(X_CO, frame.utime, &kf.X_CO);
  wire::ToLcm(X_WC, frame.utime, &kf.X_WC);
  kf.depth_intrinsics = frame.depth_intrinsics;
  image::Depth16 depth = frame_depth;
  if (mask != nullptr && mask->width == depth.width && mask->height == depth.height) {
    for (size_t i = 0; i < depth.data.size(); ++i) {
      if (mask->data[i] == 0) depth.data[i] = 0;
    }
  }
  kf.depth = wire::EncodeDepth(depth, frame.depth.compression, frame.utime);
  // The scene past the object (the depth off its mask) near the object, PNG: fusion's volume
  // sees as far as it.
  kf.has_scene_depth =
      mask != nullptr && mask->width == depth.width && mask->height == depth.height;
  if (kf.has_scene_depth) {
    kf.scene_depth = wire::EncodeDepth(SceneDepthNearMask(frame_depth, *mask),
                                       aurora::image_t::COMPRESSION_PNG, frame.utime);
  }
  kf.scene_depth.utime = frame.utime;
  kf.has_color = false;
  kf.color = aurora::image_t{};
  kf.color.utime = frame.utime;
  // The colour goes along when it is registered to the depth (the same intrinsics and size),
  // masked like the depth and compressed as the camera sent it (JPEG from the sim camera).
  if (wire::SameCamera(frame.color_intrinsics, frame.depth_intrinsics) &&
      frame.color.size_bytes > 0) {
    image::Rgb8 color = wire::DecodeRgb(frame.color);
    if (color.width == depth.width && color.height == depth.height) {
      for (size_t i = 0; i < depth.data.size(); ++i) {
        if (depth.data[i] == 0) {
          color.data[3 * i] = color.data[3 * i + 1] = color.data[3 * i + 2] = 0;
        }
      }
      kf.color = wire::EncodeRgb(color, frame.color.compression, frame.utime);
      kf.has_color = true;
    }
  }
  return kf;
}

}  // namespace aurora::tracker
