#include "services/tracker/core/feature_tracker.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <time.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>

#include "common/geometry/angles.h"
#include "services/tracker/core/keyframe_filter.h"

namespace aurora::tracker {
namespace {

// Why ORB is the default: measured with `aurora-bench-tracker --true-mask --noise-free
// --seconds-per-axis 1 --set 'feature_type: F ...'` (features only) on the sim cube and pepper
// (~50-65 px across at 0.55 m): keypoints with depth per frame (median) ORB 296 / 177, AKAZE
// 15 / 13, SIFT (contrast threshold 0.01) 47 / 31; AKAZE lost 82-85 of 90 frames for want of
// inliers, SIFT tracked the cube but with a 11 deg max error. ORB on the crop upsampled x2
// (detect_scale) is the only one with enough keypoints on objects this small; 1-2 ms a frame.

using Vec3 = Eigen::Vector3d;
using Iso3 = Eigen::Isometry3d;
using geometry::DegToRad;

// CPU time of the calling thread in ms: what the tracker costs on its core, however busy the
// machine is.
double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * ts.tv_sec + 1e-6 * ts.tv_nsec;
}

double RotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1) / 2, -1.0, 1.0);
  return std::acos(c);
}

// A masked depth point with its normal (both in its view's camera frame).
struct DensePoint {
  int u = 0, v = 0;
  Vec3 p = Vec3::Zero();
  Vec3 n = Vec3::Zero();
};

// What the tracker keeps of a frame (the previous frame, a pool keyframe).
struct View {
  std::vector<Vec3> kp;           // keypoints back-projected, camera frame
  cv::Mat desc;                   // one row per keypoint
  std::vector<DensePoint> dense;  // masked depth at dense_stride_px (source of dense terms)
  // Keyframes only: the masked depth at keyframe_map_stride_px as a grid (target of dense
  // terms): cell (i, j) is pixel (i * stride, j * stride), map[] indexes map_points or -1.
  int map_w = 0, map_h = 0, map_stride = 1;
  std::vector<int> map;
  std::vector<DensePoint> map_points;
  config::CameraModel k;
  Iso3 T_OC = Iso3::Identity();  // this view's camera in O (= X_CO^-1)
  int64_t frame = 0;             // the frame it was made from (0: the first)
};

// A correspondence: a reference point in O and the current frame's point in its camera.
struct Corr {
  Vec3 p_O;
  Vec3 p_C;
};

class FrameImages {
 public:
  explicit FrameImages(const TrackerInput& in) : in_(in) {}
  int width() const { return in_.depth->width; }
  int height() const { return in_.depth->height; }
  bool InMask(int u, int v) const {
    return u >= 0 && v >= 0 && u < width() && v < height() &&
           in_.mask->data[static_cast<size_t>(v) * width() + u] != 0;
  }
  bool InImage(int u, int v) const { return u >= 0 && v >= 0 && u < width() && v < height(); }
  // Removed by the segmentation as the hand's (TrackerInput::removed; false when unknown).
  bool Removed(int u, int v) const {
    return in_.removed != nullptr && InImage(u, v) && in_.removed->width == width() &&
           in_.removed->height == height() &&
           in_.removed->data[static_cast<size_t>(v) * width() + u] != 0;
  }
  // Depth in metres (0: invalid or outside).
  double Z(int u, int v) const {
    if (u < 0 || v < 0 || u >= width() || v >= height()) return 0;
    return 1e-3 * in_.depth->data[static_cast<size_t>(v) * width() + u];
  }
  // Pixel (u, v) (integer index; its centre is at u + 0.5 as the renderer casts) at depth z.
  Vec3 BackProject(double u, double v, double z) const {
    const config::CameraModel& k = in_.camera;
    return {(u + 0.5 - k.cx_px) / k.fx_px * z, (v + 0.5 - k.cy_px) / k.fy_px * z, z};
  }
  // The mean depth of the 3x3 pixels around (u, v) on the same surface as it (within 5 mm):
  // a third of the noise of one pixel. 0 when (u, v) has none.
  double SmoothZ(int u, int v) const {
    const double zc = Z(u, v);
    if (zc <= 0) return 0;
    double sum = 0;
    int n = 0;
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        const double z = Z(u + du, v + dv);
        if (z > 0 && std::abs(z - zc) < 0.005) {
          sum += z;
          ++n;
        }
      }
    }
    return sum / n;
  }
  // The normal at (u, v) from the smoothed points r px away on each side on the same surface
  // (depth within max_jump_m of the centre), facing the camera.
  bool Normal(int u, int v, int r, double max_jump_m, Vec3* n) const {
    const double z = SmoothZ(u, v);
    if (z <= 0) return false;
    const Vec3 p = BackProject(u, v, z);
    auto side = [&](int uu, int vv, Vec3* q) {
      const double zz = SmoothZ(uu, vv);
      if (zz <= 0 || std::abs(zz - z) >= max_jump_m) return false;
      *q = BackProject(uu, vv, zz);
      return true;
    };
    auto diff = [&](int du, int dv, Vec3* d) {
      Vec3 pa, pb;
      const bool a = side(u + du, v + dv, &pa), b = side(u - du, v - dv, &pb);
      if (!a && !b) return false;
      *d = (a ? pa : p) - (b ? pb : p);
      return true;
    };
    Vec3 dx, dy;
    if (!diff(r, 0, &dx) || !diff(0, r, &dy)) return false;
    Vec3 c = dx.cross(dy);
    const double norm = c.norm();
    if (!(norm > 0)) return false;
    c /= norm;
    if (c.dot(p) > 0) c = -c;
    *n = c;
    return true;
  }

 private:
  const TrackerInput& in_;
};

// Ceres residuals. Every pose is a camera in O, moved on the left by a twist-like block
// d = (angle-axis, translation): T_OC = E(d) T_OC0, so a point q = T_OC0 p becomes E(d) q.
template <typename T>
void Apply(const T* d, const Vec3& q, T* out) {
  const T qt[3] = {T(q.x()), T(q.y()), T(q.z())};
  ceres::AngleAxisRotatePoint(d, qt, out);
  out[0] += d[3];
  out[1] += d[4];
  out[2] += d[5];
}

struct PointToPoint {
  PointToPoint(const Vec3& a_, const Vec3& b_, double w_) : a(a_), b(b_), w(w_) {}
  template <typename T>
  bool operator()(const T* da, const T* db, T* r) const {
    T pa[3], pb[3];
    Apply(da, a, pa);
    Apply(db, b, pb);
    for (int i = 0; i < 3; ++i) r[i] = T(w) * (pa[i] - pb[i]);
    return true;
  }
  Vec3 a, b;
  double w;
};

struct PointToPlane {
  PointToPlane(const Vec3& s_, const Vec3& t_, const Vec3& n_, double w_)
      : s(s_), t(t_), n(n_), w(w_) {}
  template <typename T>
  bool operator()(const T* ds, const T* dt, T* r) const {
    T ps[3], pt[3], nt[3];
    Apply(ds, s, ps);
    Apply(dt, t, pt);
    const T nn[3] = {T(n.x()), T(n.y()), T(n.z())};
    ceres::AngleAxisRotatePoint(dt, nn, nt);
    r[0] = T(w) * (nt[0] * (ps[0] - pt[0]) + nt[1] * (ps[1] - pt[1]) + nt[2] * (ps[2] - pt[2]));
    return true;
  }
  Vec3 s, t, n;
  double w;
};

// The same with the second pose fixed (the frame solve: references do not move): half the
// derivatives.
struct PointToPointFixed {
  PointToPointFixed(const Vec3& a_, const Vec3& b_, double w_) : a(a_), b(b_), w(w_) {}
  template <typename T>
  bool operator()(const T* da, T* r) const {
    T pa[3];
    Apply(da, a, pa);
    for (int i = 0; i < 3; ++i) r[i] = T(w) * (pa[i] - T(b[i]));
    return true;
  }
  Vec3 a, b;
  double w;
};

struct PointToPlaneFixed {
  PointToPlaneFixed(const Vec3& s_, const Vec3& t_, const Vec3& n_, double w_)
      : s(s_), t(t_), n(n_), w(w_) {}
  template <typename T>
  bool operator()(const T* ds, T* r) const {
    T ps[3];
    Apply(ds, s, ps);
    r[0] = T(w) * (T(n[0]) * (ps[0] - T(t[0])) + T(n[1]) * (ps[1] - T(t[1])) +
                   T(n[2]) * (ps[2] - T(t[2])));
    return true;
  }
  Vec3 s, t, n;
  double w;
};

Iso3 FromBlock(const double* d) {
  Iso3 E = Iso3::Identity();
  const Vec3 aa(d[0], d[1], d[2]);
  if (aa.norm() > 0) E.linear() = Eigen::AngleAxisd(aa.norm(), aa.normalized()).toRotationMatrix();
  E.translation() = Vec3(d[3], d[4], d[5]);
  return E;
}

}  // namespace

struct FeatureTracker::Impl {
  explicit Impl(const config::FeatureTrackerOptions& o) : opt(o) {
    // One core: the service's loop is single-threaded and the budget is per core.
    cv::setNumThreads(1);
    switch (opt.feature_type()) {
      case config::FeatureTrackerOptions::AKAZE:
        detector = cv::AKAZE::create(cv::AKAZE::DESCRIPTOR_MLDB, 0, 3, 0.0005f, 3, 3);
        norm = cv::NORM_HAMMING;
        break;
      case config::FeatureTrackerOptions::SIFT:
        detector = cv::SIFT::create(opt.max_features(), 3, 0.01);
        norm = cv::NORM_L2;
        break;
      default:
        // Small patches: the object is ~50 px across at 0.55 m.
        detector = cv::ORB::create(opt.max_features(), 1.2f, 3, kOrbEdge, 0, 2,
                                   cv::ORB::HARRIS_SCORE, kOrbEdge, 10);
        norm = cv::NORM_HAMMING;
        break;
    }
  }

  static constexpr int kOrbEdge = 15;

  ~Impl() {
    if (pool_worker.joinable()) pool_worker.join();
  }

  TrackResult Track(const TrackerInput& in, FeatureTrackerStats* stats);
  void Reset() {
    if (pool_worker.joinable()) pool_worker.join();
    pool_job = PoolJob{};
    pool.clear();
    initialised = false;
    lost = false;
    have_prev = false;
    have_lost_velocity = false;
    frame_index = 0;
  }

  // Steps.
  View MakeView(const FrameImages& img, const TrackerInput& in, int* mask_px, Vec3* centroid);
  void AddMap(const FrameImages& img, View* view) const;
  void MatchGated(const View& cur, const View& ref, const Iso3& X_CO_pred, double gate_m,
                  std::vector<Corr>* out) const;
  void MatchRatio(const View& cur, const View& ref, std::vector<Corr>* out) const;
  // Best X_CO (p_C = X_CO p_O) by RANSAC; the inliers go to *inliers. False: too few.
  // `admit`, when given, rejects hypotheses (and the refit) it returns false for.
  bool Ransac(const std::vector<Corr>& corrs, int iterations, std::mt19937_64* rng, Iso3* X_CO,
              std::vector<Corr>* inliers,
              const std::function<bool(const Iso3&)>& admit = nullptr) const;
  // Ceres on the current view's pose against fixed references (feature inliers, dense terms
  // against `refs`); returns the number of dense residuals.
  int RefineFrame(const std::vector<Corr>& inliers, const std::vector<const View*>& refs,
                  View* cur) const;
  // Dense point-to-plane residuals of src's points against tgt's map (dt null: tgt fixed).
  // The views' poses are given (T_src, T_tgt): the pool optimisation works on its own copy.
  void AddDense(const View& src, const View& tgt, const Iso3& T_src, const Iso3& T_tgt, double* ds,
                double* dt, ceres::LossFunction* loss, ceres::Problem* problem, int* count,
                int stride_mult) const;
  // The joint pool optimisation: built for its current outer iteration from the pool's poses
  // (BuildPoolJob), solved in slices of Ceres iterations (StepPoolJob: true while more are to
  // come; at the end of an outer iteration the poses are updated and the next one built), the
  // updates applied to the pool (ApplyPoolJob). OptimisePool runs all of it at once.
  bool BuildPoolJob();
  bool StepPoolJob(int max_iterations);
  void ApplyPoolJob();
  double OptimisePool();
  // The job's poses start as the pool's (StartPoolJob) and go back to it (CommitPoolJob).
  void StartPoolJob(bool async);
  void CommitPoolJob();
  // pool_join_frames: waits for the worker's job, moves the pool, the last frame and the
  // velocity with it; false when none was running. Its figures go to r.
  bool JoinPoolWorker(TrackResult* r);
  // The pool cross-check (min_keyframe_agreement): true when the nearest keyframe's
  // ratio-test matches that agree with some rigid motion agree with X_CO too.
  bool AgreesWithNearestKeyframe(const View& cur, const Iso3& X_CO, std::mt19937_64* rng) const;
  // The view check of a relocalised pose (relocalise_min_view_agreement): the share of the
  // nearest keyframes' camera-facing map points, moved by X_CO, that land on the mask at the
  // frame's depth, of those not hidden by something nearer. -1: no point to judge by.
  double ViewAgreement(const FrameImages& img, const config::CameraModel& k,
                       const Iso3& X_CO) const;
  std::vector<const View*> NearestKeyframes(const Eigen::Matrix3d& R_CO, int n) const;
  // The n pool keyframes nearest to X_CO in pose: rotation in degrees plus translation in mm.
  std::vector<const View*> NearestKeyframesInPose(const Iso3& X_CO, int n) const;
  void MaybeAddKeyframe(const FrameImages& img, View* cur, TrackResult* r,
                        FeatureTrackerStats* stats);

  const config::FeatureTrackerOptions opt;
  cv::Ptr<cv::Feature2D> detector;
  int norm = cv::NORM_HAMMING;

  std::vector<View> pool;  // pool[0] is the first frame (fixed)
  struct PoolJob {
    bool active = false;
    int outer = 0;
    int iterations = 0;  // Ceres iterations of this outer iteration so far
    std::vector<std::array<double, 6>> d;
    std::unique_ptr<ceres::HuberLoss> feature_loss, dense_loss;
    std::unique_ptr<ceres::Problem> problem;  // declared last: destroyed first
    std::vector<std::pair<std::pair<int, int>, std::vector<std::vector<cv::DMatch>>>> knn_cache;
    std::vector<Iso3> T;  // the pool's T_OC as the job has them (pool[i] <-> T[i])
    bool async = false;   // on the worker: the pool takes T at the join only
    int64_t refused = 0;  // updates refused (pool_updates_refused, added at the commit)
  };
  PoolJob pool_job;
  // pool_join_frames > 0: the worker running the job, the frame it is joined at (frame_index),
  // its CPU time.
  std::thread pool_worker;
  int64_t pool_join_at = 0;
  double pool_worker_ms = 0;
  bool initialised = false;
  bool lost = false;
  bool have_prev = false;
  View prev;
  Iso3 X_CO_prev = Iso3::Identity();
  Iso3 X_CO_prev2 = Iso3::Identity();
  bool have_velocity = false;
  // The velocity (X_CO(t) X_CO(t-1)^-1) at the last tracked frame, carried on through a loss
  // (relocalise_extrapolate).
  Iso3 V_lost = Iso3::Identity();
  bool have_lost_velocity = false;
  int frames_since_tracked = 0;  // lost frames since the last tracked one
  int64_t pool_updates_refused = 0;
  int64_t frame_index = 0;
};

View FeatureTracker::Impl::MakeView(const FrameImages& img, const TrackerInput& in, int* mask_px,
                                    Vec3* centroid) {
  View view;
  view.k = in.camera;
  view.frame = frame_index - 1;
  const int w = img.width(), h = img.height();
  int u0 = w, v0 = h, u1 = -1, v1 = -1;
  int n = 0;
  Vec3 sum = Vec3::Zero();
  int nz = 0;
  for (int v = 0; v < h; ++v) {
    const uint8_t* m = in.mask->data.data() + static_cast<size_t>(v) * w;
    for (int u = 0; u < w; ++u) {
      if (m[u] == 0) continue;
      ++n;
      u0 = std::min(u0, u);
      u1 = std::max(u1, u);
      v0 = std::min(v0, v);
      v1 = std::max(v1, v);
      const double z = img.Z(u, v);
      if (z > 0) {
        sum += img.BackProject(u, v, z);
        ++nz;
      }
    }
  }
  *mask_px = n;
  *centroid = nz > 0 ? Vec3(sum / nz) : Vec3::Zero();
  if (n < opt.min_mask_px()) return view;

  // Keypoints on the mask's bounding box (plus the detector's border), on the eroded mask.
  const int margin = kOrbEdge + 2;
  const cv::Rect rect(std::max(0, u0 - margin), std::max(0, v0 - margin),
                      std::min(w, u1 + margin + 1) - std::max(0, u0 - margin),
                      std::min(h, v1 + margin + 1) - std::max(0, v0 - margin));
  const cv::Mat rgb(h, w, CV_8UC3, const_cast<uint8_t*>(in.color->data.data()));
  const cv::Mat mask(h, w, CV_8UC1, const_cast<uint8_t*>(in.mask->data.data()));
  cv::Mat gray, mask_crop;
  cv::cvtColor(rgb(rect), gray, cv::COLOR_RGB2GRAY);
  if (opt.mask_erode_px() > 0) {
    const int e = opt.mask_erode_px();
    cv::erode(mask(rect), mask_crop,
              cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * e + 1, 2 * e + 1)));
  } else {
    mask_crop = mask(rect).clone();
  }
  // Upsampled: the object is small (~50 px), and ORB locates corners to a pixel of the image
  // it is given (half a pixel of the frame at scale 2).
  const double sc = opt.detect_scale();
  if (sc != 1) {
    cv::resize(gray, gray, cv::Size(), sc, sc, cv::INTER_LINEAR);
    cv::resize(mask_crop, mask_crop, cv::Size(), sc, sc, cv::INTER_NEAREST);
  }
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  detector->detectAndCompute(gray, mask_crop, kps, desc);
  std::vector<int> rows;
  for (size_t i = 0; i < kps.size(); ++i) {
    const double u = (kps[i].pt.x + 0.5) / sc - 0.5 + rect.x;
    const double v = (kps[i].pt.y + 0.5) / sc - 0.5 + rect.y;
    const int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
    const double zc = img.Z(iu, iv);
    if (zc <= 0 || !img.InMask(iu, iv)) continue;
    view.kp.push_back(img.BackProject(u, v, img.SmoothZ(iu, iv)));
    rows.push_back(static_cast<int>(i));
  }
  view.desc = cv::Mat(static_cast<int>(rows.size()), desc.cols, desc.type());
  for (size_t i = 0; i < rows.size(); ++i) desc.row(rows[i]).copyTo(view.desc.row(i));

  // Dense source points.
  const int s = opt.dense_stride_px();
  const int r = 4;  // normals from points 4 px away
  for (int v = v0; v <= v1; v += s) {
    for (int u = u0; u <= u1; u += s) {
      if (!img.InMask(u, v)) continue;
      const double z = img.Z(u, v);
      if (z <= 0) continue;
      DensePoint d;
      d.u = u;
      d.v = v;
      if (!img.Normal(u, v, r, 0.01, &d.n)) continue;
      d.p = img.BackProject(u, v, img.SmoothZ(u, v));
      view.dense.push_back(d);
    }
  }
  return view;
}

void FeatureTracker::Impl::AddMap(const FrameImages& img, View* view) const {
  const int s = opt.keyframe_map_stride_px();
  view->map_stride = s;
  view->map_w = (img.width() + s - 1) / s;
  view->map_h = (img.height() + s - 1) / s;
  view->map.assign(static_cast<size_t>(view->map_w) * view->map_h, -1);
  for (int j = 0; j < view->map_h; ++j) {
    for (int i = 0; i < view->map_w; ++i) {
      const int u = i * s, v = j * s;
      if (!img.InMask(u, v)) continue;
      const double z = img.Z(u, v);
      if (z <= 0) continue;
      DensePoint d;
      d.u = u;
      d.v = v;
      if (!img.Normal(u, v, 4, 0.01, &d.n)) continue;
      d.p = img.BackProject(u, v, img.SmoothZ(u, v));
      view->map[static_cast<size_t>(j) * view->map_w + i] =
          static_cast<int>(view->map_points.size());
      view->map_points.push_back(d);
    }
  }
}

void FeatureTracker::Impl::MatchGated(const View& cur, const View& ref, const Iso3& X_CO_pred,
                                      double gate_m, std::vector<Corr>* out) const {
  if (cur.desc.empty() || ref.desc.empty()) return;
  cv::BFMatcher matcher(norm);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(cur.desc, ref.desc, knn, 4);
  const double gate2 = gate_m * gate_m;
  const Iso3 X_CR = X_CO_pred * ref.T_OC;  // reference camera in the predicted current camera
  for (const auto& cands : knn) {
    // The best candidate in the gate, when clearly better than the next one in it.
    const cv::DMatch* first = nullptr;
    const cv::DMatch* second = nullptr;
    for (const cv::DMatch& m : cands) {
      const Vec3 p = X_CR * ref.kp[m.trainIdx];
      if ((p - cur.kp[m.queryIdx]).squaredNorm() < gate2) {
        if (first == nullptr) {
          first = &m;
        } else {
          second = &m;
          break;
        }
      }
    }
    if (first == nullptr) continue;
    if (second != nullptr && first->distance >= opt.match_ratio() * second->distance) continue;
    out->push_back({ref.T_OC * ref.kp[first->trainIdx], cur.kp[first->queryIdx]});
  }
}

void FeatureTracker::Impl::MatchRatio(const View& cur, const View& ref,
                                      std::vector<Corr>* out) const {
  if (cur.desc.rows < 2 || ref.desc.rows < 2) return;
  cv::BFMatcher matcher(norm);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(cur.desc, ref.desc, knn, 2);
  for (const auto& c : knn) {
    if (c.size() == 2 && c[0].distance < opt.relocalise_ratio() * c[1].distance) {
      out->push_back({ref.T_OC * ref.kp[c[0].trainIdx], cur.kp[c[0].queryIdx]});
    }
  }
}

bool FeatureTracker::Impl::Ransac(const std::vector<Corr>& corrs, int iterations,
                                  std::mt19937_64* rng, Iso3* X_CO, std::vector<Corr>* inliers,
                                  const std::function<bool(const Iso3&)>& admit) const {
  const int n = static_cast<int>(corrs.size());
  if (n < 3) return false;
  const double thr2 = opt.ransac_inlier_m() * opt.ransac_inlier_m();
  const double tol = 2 * opt.ransac_inlier_m();
  int best = 0;
  Iso3 best_X = Iso3::Identity();
  Eigen::Matrix3d src, dst;
  for (int it = 0; it < iterations; ++it) {
    const int a = static_cast<int>((*rng)() % n);
    const int b = static_cast<int>((*rng)() % n);
    const int c = static_cast<int>((*rng)() % n);
    if (a == b || b == c || a == c) continue;
    const int idx[3] = {a, b, c};
    // Rigid motions keep distances: most bad samples fail this before any fit.
    bool ok = true;
    for (int i = 0; i < 3 && ok; ++i) {
      const Corr& p = corrs[idx[i]];
      const Corr& q = corrs[idx[(i + 1) % 3]];
      const double dO = (p.p_O - q.p_O).norm(), dC = (p.p_C - q.p_C).norm();
      ok = std::abs(dO - dC) < tol && dO > 0.005;
    }
    if (!ok) continue;
    for (int i = 0; i < 3; ++i) {
      src.col(i) = corrs[idx[i]].p_O;
      dst.col(i) = corrs[idx[i]].p_C;
    }
    // Collinear samples do not fix the rotation.
    if ((src.col(1) - src.col(0)).cross(src.col(2) - src.col(0)).norm() < 1e-5) continue;
    Iso3 X(Eigen::umeyama(src, dst, false));
    if (admit && !admit(X)) continue;
    int count = 0;
    for (const Corr& k : corrs) count += (X * k.p_O - k.p_C).squaredNorm() < thr2 ? 1 : 0;
    if (count > best) {
      best = count;
      best_X = X;
    }
  }
  if (best < 3) return false;
  // Refit on all inliers (twice: the set can grow).
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Corr> in;
    for (const Corr& k : corrs) {
      if ((best_X * k.p_O - k.p_C).squaredNorm() < thr2) in.push_back(k);
    }
    if (in.size() < 3) return false;
    Eigen::Matrix3Xd s(3, in.size()), d(3, in.size());
    for (size_t i = 0; i < in.size(); ++i) {
      s.col(i) = in[i].p_O;
      d.col(i) = in[i].p_C;
    }
    best_X = Iso3(Eigen::umeyama(s, d, false));
    *inliers = std::move(in);
  }
  *X_CO = best_X;
  return true;
}

void FeatureTracker::Impl::AddDense(const View& src, const View& tgt, const Iso3& T_src,
                                    const Iso3& T_tgt, double* ds, double* dt,
                                    ceres::LossFunction* loss, ceres::Problem* problem, int* count,
                                    int stride_mult) const {
  const double max_d2 = opt.dense_max_distance_m() * opt.dense_max_distance_m();
  const double min_cos = std::cos(DegToRad(opt.dense_max_normal_angle_deg()));
  const Iso3 T_KO = T_tgt.inverse();
  const config::CameraModel& k = tgt.k;
  const double w = std::sqrt(opt.dense_weight());
  for (size_t i = 0; i < src.dense.size(); i += stride_mult) {
    const DensePoint& d = src.dense[i];
    const Vec3 q = T_src * d.p;
    const Vec3 p_K = T_KO * q;
    if (p_K.z() <= 0) continue;
    const double u = k.fx_px * p_K.x() / p_K.z() + k.cx_px - 0.5;
    const double v = k.fy_px * p_K.y() / p_K.z() + k.cy_px - 0.5;
    const int ci = static_cast<int>(std::lround(u / tgt.map_stride));
    const int cj = static_cast<int>(std::lround(v / tgt.map_stride));
    if (ci < 0 || cj < 0 || ci >= tgt.map_w || cj >= tgt.map_h) continue;
    const int m = tgt.map[static_cast<size_t>(cj) * tgt.map_w + ci];
    if (m < 0) continue;
    const DensePoint& t = tgt.map_points[m];
    const Vec3 r_O = T_tgt * t.p;
    const Vec3 n_O = T_tgt.linear() * t.n;
    if ((q - r_O).squaredNorm() > max_d2) continue;
    if ((T_src.linear() * d.n).dot(n_O) < min_cos) continue;
    if (dt == nullptr) {
      problem->AddResidualBlock(new ceres::AutoDiffCostFunction<PointToPlaneFixed, 1, 6>(
                                    new PointToPlaneFixed(q, r_O, n_O, w)),
                                loss, ds);
    } else {
      problem->AddResidualBlock(
          new ceres::AutoDiffCostFunction<PointToPlane, 1, 6, 6>(new PointToPlane(q, r_O, n_O, w)),
          loss, ds, dt);
    }
    ++*count;
  }
}

int FeatureTracker::Impl::RefineFrame(const std::vector<Corr>& inliers,
                                      const std::vector<const View*>& refs, View* cur) const {
  int dense = 0;
  const double wf = std::sqrt(opt.feature_weight());
  for (int outer = 0; outer < opt.frame_outer_iterations(); ++outer) {
    double d[6] = {0, 0, 0, 0, 0, 0};
    // One loss of each kind for all residuals (the problem does not own them).
    ceres::HuberLoss feature_loss(opt.feature_huber_m() * wf);
    ceres::HuberLoss dense_loss(opt.dense_huber_m() * std::sqrt(opt.dense_weight()));
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    problem.AddParameterBlock(d, 6);
    for (const Corr& c : inliers) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointToPointFixed, 3, 6>(
                                   new PointToPointFixed(cur->T_OC * c.p_C, c.p_O, wf)),
                               &feature_loss, d);
    }
    dense = 0;
    if (opt.dense_weight() > 0) {
      for (const View* ref : refs) {
        AddDense(*cur, *ref, cur->T_OC, ref->T_OC, d, nullptr, &dense_loss, &problem, &dense, 1);
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = opt.frame_solver_iterations();
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    cur->T_OC = FromBlock(d) * cur->T_OC;
  }
  return dense;
}

double FeatureTracker::Impl::ViewAgreement(const FrameImages& img, const config::CameraModel& k,
                                           const Iso3& X_CO) const {
  const double tol = opt.view_depth_tolerance_m();
  int agree = 0, judged = 0;
  for (const View* kf : NearestKeyframes(X_CO.linear(), opt.view_keyframes())) {
    const Iso3 X_CK = X_CO * kf->T_OC;  // the keyframe's camera in the current camera
    for (const DensePoint& d : kf->map_points) {
      const Vec3 p = X_CK * d.p;
      const Vec3 n = X_CK.linear() * d.n;
      if (p.z() <= 1e-3 || n.dot(p) >= 0) continue;  // behind the camera, or facing away
      const int u = static_cast<int>(std::floor(k.fx_px * p.x() / p.z() + k.cx_px));
      const int v = static_cast<int>(std::floor(k.fy_px * p.y() / p.z() + k.cy_px));
      const double z = img.Z(u, v);
      const bool in_mask = img.InMask(u, v);
      // Hidden: something not the object's (a finger) nearer than the point.
      if (!in_mask && z > 0 && z < p.z() - tol) continue;
      // view_neutral_removed: off the image, or where the segmentation removed the hand (the
      // object may lie there, cut off the mask): neither for nor against.
      if (!in_mask && opt.view_neutral_removed() && (!img.InImage(u, v) || img.Removed(u, v))) {
        continue;
      }
      ++judged;
      if (in_mask && z > 0 && std::abs(z - p.z()) <= tol) ++agree;
    }
  }
  return judged == 0 ? -1 : static_cast<double>(agree) / judged;
}

namespace {

// The n keyframes of `pool` with the smallest `distance` (ties by pool index).
template <class Distance>
std::vector<const View*> Nearest(const std::vector<View>& pool, int n, Distance distance) {
  std::vector<std::pair<double, int>> by_distance;
  for (size_t i = 0; i < pool.size(); ++i) {
    by_distance.emplace_back(distance(pool[i]), static_cast<int>(i));
  }
  std::sort(by_distance.begin(), by_distance.end());
  std::vector<const View*> out;
  for (int i = 0; i < n && i < static_cast<int>(by_distance.size()); ++i) {
    out.push_back(&pool[by_distance[i].second]);
  }
  return out;
}

}  // namespace

std::vector<const View*> FeatureTracker::Impl::NearestKeyframes(const Eigen::Matrix3d& R_CO,
                                                                int n) const {
  return Nearest(pool, n,
                 [&](const View& k) { return RotationAngle(R_CO, k.T_OC.linear().transpose()); });
}

std::vector<const View*> FeatureTracker::Impl::NearestKeyframesInPose(const Iso3& X_CO,
                                                                      int n) const {
  // Degrees plus millimetres.
  return Nearest(pool, n, [&](const View& k) {
    const Iso3 X_CK = k.T_OC.inverse();
    return RotationAngle(X_CO.linear(), X_CK.linear()) / DegToRad(1.0) +
           1e3 * (X_CO.translation() - X_CK.translation()).norm();
  });
}

bool FeatureTracker::Impl::AgreesWithNearestKeyframe(const View& cur, const Iso3& X_CO,
                                                     std::mt19937_64* rng) const {
  if (opt.min_keyframe_agreement() <= 0 || pool.empty()) return true;
  std::vector<Corr> corrs;
  MatchRatio(cur, *NearestKeyframes(X_CO.linear(), 1).front(), &corrs);
  Iso3 X_best;
  std::vector<Corr> best;
  // Too few matches agree on any motion: nothing to judge by.
  if (!Ransac(corrs, opt.ransac_iterations(), rng, &X_best, &best) ||
      static_cast<int>(best.size()) < opt.relocalise_min_inliers()) {
    return true;
  }
  const double thr2 = 4 * opt.ransac_inlier_m() * opt.ransac_inlier_m();
  int agree = 0;
  for (const Corr& c : best) agree += (X_CO * c.p_O - c.p_C).squaredNorm() < thr2 ? 1 : 0;
  return agree >= opt.min_keyframe_agreement() * static_cast<double>(best.size());
}

bool FeatureTracker::Impl::BuildPoolJob() {
  PoolJob& job = pool_job;
  const int n = static_cast<int>(std::min(pool.size(), job.T.size()));
  const std::vector<Iso3>& T = job.T;  // the poses the job works on (not the pool's)
  job.problem.reset();
  job.active = false;
  if (n < 2 || job.outer >= opt.pool_outer_iterations()) return false;
  const double wf = std::sqrt(opt.feature_weight());
  // The pool's poses are already good: matches within twice the RANSAC inlier distance.
  const double gate2 = 4 * opt.ransac_inlier_m() * opt.ransac_inlier_m();
  std::vector<std::pair<std::pair<int, int>, std::vector<std::vector<cv::DMatch>>>>& knn_cache =
      job.knn_cache;
  {
    job.iterations = 0;
    job.d.assign(n, std::array<double, 6>{0, 0, 0, 0, 0, 0});
    std::vector<std::array<double, 6>>& d = job.d;
    job.feature_loss = std::make_unique<ceres::HuberLoss>(opt.feature_huber_m() * wf);
    job.dense_loss =
        std::make_unique<ceres::HuberLoss>(opt.dense_huber_m() * std::sqrt(opt.dense_weight()));
    ceres::HuberLoss& feature_loss = *job.feature_loss;
    ceres::HuberLoss& dense_loss = *job.dense_loss;
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    job.problem = std::make_unique<ceres::Problem>(po);
    ceres::Problem& problem = *job.problem;
    // The keyframes that move: all but the first, or (pool_window_keyframes) the newest and
    // its nearest in rotation.
    std::vector<bool> free(n, true);
    if (opt.pool_window_keyframes() > 0 && n > opt.pool_window_keyframes()) {
      std::vector<std::pair<double, int>> by_angle;
      for (int j = 0; j < n; ++j) {
        by_angle.emplace_back(RotationAngle(T[n - 1].linear(), T[j].linear()), j);
      }
      std::sort(by_angle.begin(), by_angle.end());
      free.assign(n, false);
      for (int k = 0; k < opt.pool_window_keyframes(); ++k) free[by_angle[k].second] = true;
    }
    free[0] = false;  // the first frame defines O
    // Neighbours: each moving keyframe with its 3 nearest in rotation within 60 degrees (the
    // fixed ones among them anchor the window).
    std::vector<std::pair<int, int>> pairs;
    for (int i = 0; i < n; ++i) {
      if (!free[i] && i != 0 && opt.pool_window_keyframes() > 0) continue;
      std::vector<std::pair<double, int>> by_angle;
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        const double a = RotationAngle(T[i].linear(), T[j].linear());
        if (a < DegToRad(60)) by_angle.emplace_back(a, j);
      }
      std::sort(by_angle.begin(), by_angle.end());
      for (size_t k = 0; k < by_angle.size() && k < 3; ++k) {
        const int j = by_angle[k].second;
        pairs.emplace_back(std::min(i, j), std::max(i, j));
      }
      if (opt.pool_window_keyframes() > 0 && free[i]) {
        // And the nearest fixed one: the window does not float as a whole.
        const auto fixed = std::find_if(by_angle.begin(), by_angle.end(),
                                        [&](const auto& a) { return !free[a.second]; });
        if (fixed != by_angle.end()) {
          pairs.emplace_back(std::min(i, fixed->second), std::max(i, fixed->second));
        }
      }
    }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    if (opt.pool_window_keyframes() > 0) {
      pairs.erase(std::remove_if(pairs.begin(), pairs.end(),
                                 [&](const auto& p) { return !free[p.first] && !free[p.second]; }),
                  pairs.end());
    }
    if (pairs.empty()) return false;
    // Only the keyframes of some pair are in the problem; those that do not move are constant.
    std::vector<bool> used(n, false);
    for (const auto& [i, j] : pairs) used[i] = used[j] = true;
    for (int i = 0; i < n; ++i) {
      if (!used[i]) continue;
      problem.AddParameterBlock(d[i].data(), 6);
      if (!free[i]) problem.SetParameterBlockConstant(d[i].data());
    }
    int dense = 0;
    const size_t max_feat = static_cast<size_t>(opt.pool_max_feature_residuals_per_pair());
    for (const auto& [i, j] : pairs) {
      const View& a = pool[i];
      const View& b = pool[j];
      // The descriptor candidates of a pair do not change between outer iterations.
      const auto cached = std::find_if(knn_cache.begin(), knn_cache.end(), [&](const auto& c) {
        return c.first.first == i && c.first.second == j;
      });
      const std::vector<std::vector<cv::DMatch>>* knn = nullptr;
      if (cached != knn_cache.end()) {
        knn = &cached->second;
      } else if (!a.desc.empty() && !b.desc.empty()) {
        knn_cache.emplace_back(std::make_pair(i, j), std::vector<std::vector<cv::DMatch>>{});
        cv::BFMatcher matcher(norm);
        matcher.knnMatch(a.desc, b.desc, knn_cache.back().second, 2);
        knn = &knn_cache.back().second;
      }
      if (knn != nullptr) {
        std::vector<std::pair<Vec3, Vec3>> found;
        for (const auto& cands : *knn) {
          for (const cv::DMatch& m : cands) {
            const Vec3 qa = T[i] * a.kp[m.queryIdx];
            const Vec3 qb = T[j] * b.kp[m.trainIdx];
            if ((qa - qb).squaredNorm() < gate2) {
              found.emplace_back(qa, qb);
              break;
            }
          }
        }
        // Bounded cost: at most max_feat of them, evenly spread over the keypoint order
        // (deterministic).
        const size_t take = std::min(found.size(), max_feat);
        for (size_t k = 0; k < take; ++k) {
          const auto& [qa, qb] = found[k * found.size() / take];
          problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<PointToPoint, 3, 6, 6>(new PointToPoint(qa, qb, wf)),
              &feature_loss, d[i].data(), d[j].data());
        }
      }
      if (opt.dense_weight() > 0) {
        // Every mult-th dense point, mult chosen so that a direction gives at most the cap.
        const int cap = opt.pool_max_dense_residuals_per_pair();
        auto mult_for = [&](const View& src) {
          const int n_src = static_cast<int>(src.dense.size());
          return std::max(opt.pool_dense_stride_mult(), (n_src + cap - 1) / std::max(cap, 1));
        };
        AddDense(a, b, T[i], T[j], d[i].data(), d[j].data(), &dense_loss, &problem, &dense,
                 mult_for(a));
        AddDense(b, a, T[j], T[i], d[j].data(), d[i].data(), &dense_loss, &problem, &dense,
                 mult_for(b));
      }
    }
  }
  job.active = true;
  return true;
}

void FeatureTracker::Impl::ApplyPoolJob() {
  PoolJob& job = pool_job;
  const int n = std::min(static_cast<int>(job.d.size()), static_cast<int>(job.T.size()));
  // The pool optimisation refines poses that were tracked; it does not relocate them. An
  // update that moves some keyframe's X_CO by more than the per-frame jump bounds
  // (max_jump_rotation_deg, max_jump_translation_m) is refused whole: measured on a 30 s
  // l_block episode (`aurora-bench-tracker --episode --log-pool l_block`), one optimisation
  // moved the eight keyframes of a loosely linked group by 19 mm at once, and the tracker
  // followed them (translation error 8 -> 28 mm for the rest of the episode).
  bool plausible = true;
  for (int i = 1; i < n && plausible; ++i) {
    const Iso3 E = FromBlock(job.d[i].data());
    const Iso3 X_old = job.T[i].inverse();
    const Iso3 X_new = (E * job.T[i]).inverse();
    plausible =
        RotationAngle(X_old.linear(), X_new.linear()) <= DegToRad(opt.max_jump_rotation_deg()) &&
        (X_old.translation() - X_new.translation()).norm() <= opt.max_jump_translation_m();
  }
  if (plausible) {
    for (int i = 1; i < n; ++i) job.T[i] = FromBlock(job.d[i].data()) * job.T[i];
  } else {
    ++job.refused;
  }
  // On the frame path the pool takes the poses at once; a worker's job waits for the join.
  if (!job.async) CommitPoolJob();
  job.problem.reset();
  job.active = false;
}

void FeatureTracker::Impl::StartPoolJob(bool async) {
  pool_job = PoolJob{};
  pool_job.async = async;
  for (const View& k : pool) pool_job.T.push_back(k.T_OC);
}

void FeatureTracker::Impl::CommitPoolJob() {
  PoolJob& job = pool_job;
  const size_t n = std::min(job.T.size(), pool.size());
  for (size_t i = 1; i < n; ++i) pool[i].T_OC = job.T[i];
  pool_updates_refused += job.refused;
  job.refused = 0;
}

bool FeatureTracker::Impl::JoinPoolWorker(TrackResult* r) {
  if (!pool_worker.joinable()) return false;
  const auto w0 = std::chrono::steady_clock::now();
  pool_worker.join();
  r->pool_join_wait_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
  r->pool_optimisation_ms = pool_worker_ms;
  // The newest keyframe (the one the job was started for: none joined since) moved by E; the
  // frames tracked since were anchored to it, so the last one moves with it.
  const Iso3 before = pool.back().T_OC;
  CommitPoolJob();
  const Iso3 E = pool.back().T_OC * before.inverse();
  if (have_prev) prev.T_OC = E * prev.T_OC;
  X_CO_prev = (E * X_CO_prev.inverse()).inverse();
  X_CO_prev2 = (E * X_CO_prev2.inverse()).inverse();
  pool_job = PoolJob{};
  return true;
}

bool FeatureTracker::Impl::StepPoolJob(int max_iterations) {
  PoolJob& job = pool_job;
  if (!job.active) return false;
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  so.max_num_iterations = std::min(max_iterations, opt.pool_solver_iterations() - job.iterations);
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, job.problem.get(), &summary);
  job.iterations += so.max_num_iterations;
  if (job.iterations < opt.pool_solver_iterations() &&
      summary.termination_type == ceres::NO_CONVERGENCE) {
    return true;  // more slices to come
  }
  ApplyPoolJob();
  ++job.outer;
  return BuildPoolJob();
}

double FeatureTracker::Impl::OptimisePool() {
  const double t0 = ThreadCpuMs();
  StartPoolJob(false);
  if (BuildPoolJob()) {
    while (StepPoolJob(opt.pool_solver_iterations())) {
    }
  }
  return ThreadCpuMs() - t0;
}

void FeatureTracker::Impl::MaybeAddKeyframe(const FrameImages& img, View* cur, TrackResult* r,
                                            FeatureTrackerStats* stats) {
  const double min_angle = DegToRad(opt.pool_min_rotation_deg());
  for (const View& k : pool) {
    if (RotationAngle(k.T_OC.linear(), cur->T_OC.linear()) < min_angle) return;
  }
  // The pool is about to change: a job still on the worker ends first, and this frame (tracked
  // against the pool before it) moves with the last keyframe as the last frame does.
  if (pool_worker.joinable()) {
    const Iso3 before = pool.back().T_OC;
    JoinPoolWorker(r);
    cur->T_OC = pool.back().T_OC * before.inverse() * cur->T_OC;
    r->X_CO = cur->T_OC.inverse();
  }
  View kf = *cur;
  AddMap(img, &kf);
  // A pool optimisation still in slices ends here with what it has (the pool changes).
  if (pool_job.active) ApplyPoolJob();
  if (static_cast<int>(pool.size()) >= opt.pool_size()) {
    // The most redundant keyframe (nearest in rotation to another) leaves; never the first.
    int worst = -1;
    double worst_angle = 1e9;
    for (size_t i = 1; i < pool.size(); ++i) {
      for (size_t j = 0; j < pool.size(); ++j) {
        if (i == j) continue;
        const double a = RotationAngle(pool[i].T_OC.linear(), pool[j].T_OC.linear());
        if (a < worst_angle) {
          worst_angle = a;
          worst = static_cast<int>(i);
        }
      }
    }
    if (worst > 0) pool.erase(pool.begin() + worst);
  }
  if (static_cast<int>(pool.size()) >= opt.pool_size()) return;  // pool_size 1: the first only
  pool.push_back(std::move(kf));
  ++stats->pool_keyframes_added;
  r->pool_keyframe_added = true;
  if (opt.pool_join_frames() > 0) {
    // Off the frame path: the worker owns pool_job until the join; the frame path only reads
    // the pool (its views and poses do not change until then).
    StartPoolJob(true);
    pool_join_at = frame_index + opt.pool_join_frames();
    pool_worker = std::thread([this] {
      const double t0 = ThreadCpuMs();
      if (BuildPoolJob()) {
        while (StepPoolJob(opt.pool_solver_iterations())) {
        }
      }
      pool_worker_ms = ThreadCpuMs() - t0;
    });
    ++stats->pool_optimisations;
    return;
  } else if (opt.pool_iterations_per_frame() == 0) {
    r->pool_optimisation_ms = OptimisePool();
  } else {
    // Off the frame path's worst case: built here, solved over the next tracked frames.
    const double t0 = ThreadCpuMs();
    StartPoolJob(false);
    BuildPoolJob();
    r->pool_optimisation_ms = ThreadCpuMs() - t0;
  }
  if (r->pool_optimisation_ms > 0) ++stats->pool_optimisations;
}

TrackResult FeatureTracker::Impl::Track(const TrackerInput& in, FeatureTrackerStats* stats) {
  TrackResult r;
  ++stats->frames;
  ++frame_index;
  // The worker's pool optimisation joins at its fixed frame (deterministic), before this frame
  // predicts its pose from the last one.
  if (pool_worker.joinable() && frame_index >= pool_join_at) JoinPoolWorker(&r);
  r.X_CO = X_CO_prev;
  const uint64_t frame_seed =
      opt.seed() ^ (0x9e3779b97f4a7c15ull * static_cast<uint64_t>(frame_index));
  std::mt19937_64 rng(frame_seed);
  auto finish_lost = [&](LostReason why) {
    r.status = TrackStatus::kLost;
    r.lost_reason = why;
    r.update_magnitude = 0;
    r.X_CO = X_CO_prev;
    r.pool_keyframes = static_cast<int>(pool.size());
    ++stats->frames_lost;
    if (initialised) {
      lost = true;
      ++frames_since_tracked;
    }
    // `prev` stays: the last tracked frame, a reference for the relocalisation.
    if (have_velocity) {
      V_lost = X_CO_prev * X_CO_prev2.inverse();
      have_lost_velocity = true;
    }
    have_velocity = false;
    return r;
  };
  if (in.mask == nullptr || in.depth == nullptr || in.color == nullptr) {
    return finish_lost(LostReason::kMaskTooSmall);
  }
  const int w = in.depth->width, h = in.depth->height;
  if (in.color->width != w || in.color->height != h || in.mask->width != w ||
      in.mask->height != h || w != in.camera.width_px || h != in.camera.height_px ||
      in.depth->data.size() != static_cast<size_t>(w) * h ||
      in.color->data.size() != static_cast<size_t>(w) * h * 3 ||
      in.mask->data.size() != static_cast<size_t>(w) * h) {
    throw image::ImageError("feature tracker: colour " + std::to_string(in.color->width) + "x" +
                            std::to_string(in.color->height) + ", depth " + std::to_string(w) +
                            "x" + std::to_string(h) + ", mask " + std::to_string(in.mask->width) +
                            "x" + std::to_string(in.mask->height) + " and intrinsics " +
                            std::to_string(in.camera.width_px) + "x" +
                            std::to_string(in.camera.height_px) + " differ");
  }
  const FrameImages img(in);
  Vec3 centroid;
  const auto ms_since = [](double t) { return ThreadCpuMs() - t; };
  double t0 = ThreadCpuMs();
  View cur = MakeView(img, in, &r.mask_px, &centroid);
  r.features_ms = ms_since(t0);
  t0 = ThreadCpuMs();
  r.features = static_cast<int>(cur.kp.size());
  if (r.mask_px < opt.min_mask_px()) return finish_lost(LostReason::kMaskTooSmall);

  if (!initialised) {
    if (r.features < opt.min_inliers()) return finish_lost(LostReason::kTooFewInliers);
    // O: the identity rotation, the origin at the centroid of the masked depth points.
    Iso3 X_CO = Iso3::Identity();
    X_CO.translation() = centroid;
    cur.T_OC = X_CO.inverse();
    View kf = cur;
    AddMap(img, &kf);
    pool.push_back(std::move(kf));
    ++stats->pool_keyframes_added;
    initialised = true;
    lost = false;
    prev = std::move(cur);
    have_prev = true;
    have_velocity = false;
    X_CO_prev = X_CO;
    r.status = TrackStatus::kTracking;
    r.X_CO = X_CO;
    r.inliers = r.features;
    r.pool_keyframe_added = true;
    r.pool_keyframes = 1;
    return r;
  }

  // Predicted pose: constant velocity in the camera frame.
  Iso3 X_pred = X_CO_prev;
  if (have_velocity) X_pred = (X_CO_prev * X_CO_prev2.inverse()) * X_CO_prev;

  std::vector<Corr> inliers;
  std::vector<Corr> frame_corrs;  // the correspondences the accepted RANSAC ran on
  Iso3 X_CO;
  bool ok = false;
  bool relocalised = false;
  if (!lost) {
    // The keyframes (they anchor the pose to the pool), and the previous frame too unless
    // match_previous_frame is off (then only when the keyframes give too few inliers).
    std::vector<Corr> corrs;
    for (const View* k : NearestKeyframes(X_pred.linear(), opt.frame_keyframes())) {
      MatchGated(cur, *k, X_pred, opt.match_gate_m(), &corrs);
    }
    r.matches = static_cast<int>(corrs.size());
    ok = Ransac(corrs, opt.ransac_iterations(), &rng, &X_CO, &inliers) &&
         static_cast<int>(inliers.size()) >= opt.min_inliers();
    if ((!ok || opt.match_previous_frame()) && have_prev) {
      MatchGated(cur, prev, X_pred, opt.match_gate_m(), &corrs);
      r.matches = static_cast<int>(corrs.size());
      ok = Ransac(corrs, opt.ransac_iterations(), &rng, &X_CO, &inliers) &&
           static_cast<int>(inliers.size()) >= opt.min_inliers();
    }
    frame_corrs = std::move(corrs);
  }
  // Through a loss, the prediction: the last velocity carried on over the lost frames
  // (relocalise_extrapolate), else the last tracked pose.
  Iso3 X_lost_pred = X_CO_prev;
  if (lost && opt.relocalise_extrapolate() && have_lost_velocity) {
    for (int i = 0; i <= std::min(frames_since_tracked, 30); ++i)
      X_lost_pred = V_lost * X_lost_pred;
  }
  const auto near_prediction = [&](const Iso3& X) {
    return RotationAngle(X.linear(), X_lost_pred.linear()) <=
               DegToRad(opt.relocalise_near_rotation_deg()) &&
           (X.translation() - X_lost_pred.translation()).norm() <=
               opt.relocalise_near_translation_m();
  };
  const bool near_views = lost && opt.relocalise_near_views();
  if (!ok && near_views) {
    // The views next to the last tracked one: ratio-test matches (no gate: the object turned
    // while it was lost), first those the prediction explains with hypotheses near it (a low
    // bar), then any hypothesis on all of them (a high bar).
    std::vector<Corr> all;
    for (const View* k : NearestKeyframesInPose(X_CO_prev, opt.relocalise_near_keyframes())) {
      MatchRatio(cur, *k, &all);
    }
    if (have_prev) MatchRatio(cur, prev, &all);
    std::vector<Corr> gated;
    const double g2 = opt.relocalise_near_gate_m() * opt.relocalise_near_gate_m();
    for (const Corr& c : all) {
      if ((X_lost_pred * c.p_O - c.p_C).squaredNorm() < g2) gated.push_back(c);
    }
    r.matches = static_cast<int>(all.size());
    ok =
        Ransac(gated, opt.relocalise_ransac_iterations(), &rng, &X_CO, &inliers, near_prediction) &&
        static_cast<int>(inliers.size()) >= opt.relocalise_near_min_inliers();
    if (ok) {
      frame_corrs = gated;
    } else {
      ok = Ransac(all, opt.relocalise_ransac_iterations(), &rng, &X_CO, &inliers) &&
           static_cast<int>(inliers.size()) >= opt.relocalise_far_min_inliers();
      if (ok) frame_corrs = all;
    }
    relocalised = ok;
  }
  if (!ok && lost && !near_views && opt.relocalise_extrapolate() && have_lost_velocity) {
    // Where the hand has turned it since: the last velocity carried on over the lost frames.
    Iso3 X_on = X_CO_prev;
    for (int i = 0; i <= std::min(frames_since_tracked, 30); ++i) X_on = V_lost * X_on;
    std::vector<Corr> corrs;
    for (const View* k : NearestKeyframes(X_on.linear(), opt.frame_keyframes())) {
      MatchGated(cur, *k, X_on, 2 * opt.match_gate_m(), &corrs);
    }
    if (have_prev) MatchGated(cur, prev, X_on, 2 * opt.match_gate_m(), &corrs);
    r.matches = static_cast<int>(corrs.size());
    ok = Ransac(corrs, opt.relocalise_ransac_iterations(), &rng, &X_CO, &inliers) &&
         static_cast<int>(inliers.size()) >= opt.relocalise_near_min_inliers();
    relocalised = ok;
    if (ok) frame_corrs = corrs;
  }
  if (!ok && lost && !near_views) {
    // Seen again where it was lost (the common case: a finger passed, the mask failed): the
    // keyframes nearest the last tracked pose, a gate three times as wide around it.
    std::vector<Corr> corrs;
    for (const View* k : NearestKeyframes(X_CO_prev.linear(), opt.frame_keyframes())) {
      MatchGated(cur, *k, X_CO_prev, 3 * opt.match_gate_m(), &corrs);
    }
    if (have_prev) MatchGated(cur, prev, X_CO_prev, 3 * opt.match_gate_m(), &corrs);
    r.matches = static_cast<int>(corrs.size());
    ok = Ransac(corrs, opt.relocalise_ransac_iterations(), &rng, &X_CO, &inliers) &&
         static_cast<int>(inliers.size()) >= opt.relocalise_min_inliers();
    relocalised = ok;
  }
  if (!ok) {
    // Relocalise against the whole pool: no prediction, the ratio test instead of the gate.
    std::vector<Corr> corrs;
    for (const View& k : pool) MatchRatio(cur, k, &corrs);
    r.matches = static_cast<int>(corrs.size());
    ok = Ransac(corrs, opt.relocalise_ransac_iterations(), &rng, &X_CO, &inliers) &&
         static_cast<int>(inliers.size()) >= (!near_views || near_prediction(X_CO)
                                                  ? opt.relocalise_min_inliers()
                                                  : opt.relocalise_far_min_inliers());
    relocalised = ok;
  }
  r.match_ms = ms_since(t0);
  if (!ok) return finish_lost(LostReason::kTooFewInliers);

  // The frame solve from X_CO and its inliers; the quality goes to r. kNone: accepted so far.
  const View cur_in = cur;
  auto solve = [&](Iso3* X) {
    const double ts = ThreadCpuMs();
    cur = cur_in;
    cur.T_OC = X->inverse();
    r.dense_residuals =
        RefineFrame(inliers, NearestKeyframes(X->linear(), opt.frame_keyframes()), &cur);
    *X = cur.T_OC.inverse();
    r.optimise_ms += ms_since(ts);
    // Quality: the inliers of the optimised pose.
    double sum2 = 0;
    int n_in = 0;
    const double thr2 = opt.ransac_inlier_m() * opt.ransac_inlier_m();
    for (const Corr& c : inliers) {
      const double e2 = (*X * c.p_O - c.p_C).squaredNorm();
      if (e2 < thr2) {
        sum2 += e2;
        ++n_in;
      }
    }
    r.inliers = n_in;
    r.residual_rms_m = n_in > 0 ? std::sqrt(sum2 / n_in) : 0;
    if (n_in < opt.min_inliers()) return LostReason::kTooFewInliers;
    if (r.residual_rms_m * 1e3 > opt.max_residual_mm()) return LostReason::kLargeResidual;
    return LostReason::kNone;
  };
  // Plausibility: against the constant-velocity prediction (after a loss, the last tracked
  // pose), the bounds widened by the frames since the last tracked one.
  // The translation bound grows with the frames lost, but only to kMaxLostJumps jumps: the
  // object is held in the hand, its position moves a few cm at most while it is unseen for
  // a second or two (rotation is not bounded so: it turns freely). Measured on a 30 s l_block
  // episode: after 25 lost frames a relocalisation against the pool took a pose 43 mm from
  // the last tracked one (120 inliers on a wrong keyframe match), kept for the rest of the
  // episode (translation error 3 -> 46 mm).
  // Rotation likewise grows by what the hand can turn the object in a frame (30 deg/s, its
  // jitter and slips: < 2 deg), not by a whole jump per frame: measured on the held-out
  // star_prism (30 s episode), a relocalisation after ~20 lost frames took the pose turned by
  // 178 deg (a symmetric twin of the view, 34 mm off) for the rest of the episode.
  constexpr double kMaxLostJumps = 3;
  constexpr double kLostRotationPerFrameDeg = 2;
  const auto max_translation_m = [&](double n) {
    return (opt.hold_lost_motion() ? std::min(n, kMaxLostJumps) : n) * opt.max_jump_translation_m();
  };
  const auto max_rotation_rad = [&](double n) {
    return DegToRad(opt.hold_lost_motion()
                        ? opt.max_jump_rotation_deg() + (n - 1) * kLostRotationPerFrameDeg
                        : n * opt.max_jump_rotation_deg());
  };
  auto plausible = [&](const Iso3& X) {
    const Iso3& ref = lost ? X_CO_prev : X_pred;
    const double n = 1 + frames_since_tracked;
    return RotationAngle(X.linear(), ref.linear()) <= max_rotation_rad(n) &&
           (X.translation() - ref.translation()).norm() <= max_translation_m(n) &&
           AgreesWithNearestKeyframe(cur_in, X, &rng);
  };
  LostReason why = solve(&X_CO);
  if (why == LostReason::kNone && !plausible(X_CO)) {
    ++stats->implausible_updates;
    why = LostReason::kLargeResidual;
    // The motion bounds only (the keyframe check needs the refined pose).
    const std::function<bool(const Iso3&)> within = [&](const Iso3& X) {
      const Iso3& ref = lost ? X_CO_prev : X_pred;
      const double n = 1 + frames_since_tracked;
      return RotationAngle(X.linear(), ref.linear()) <= max_rotation_rad(n) &&
             (X.translation() - ref.translation()).norm() <= max_translation_m(n);
    };
    // First the frame's own (gated) matches with only plausible hypotheses, then a
    // relocalisation against the whole pool, with plausible hypotheses too.
    if (!frame_corrs.empty() &&
        Ransac(frame_corrs, opt.relocalise_ransac_iterations(), &rng, &X_CO, &inliers, within) &&
        static_cast<int>(inliers.size()) >= opt.min_inliers()) {
      why = solve(&X_CO);
      if (why == LostReason::kNone && !plausible(X_CO)) why = LostReason::kLargeResidual;
    }
    if (why != LostReason::kNone) {
      std::vector<Corr> corrs;
      for (const View& k : pool) MatchRatio(cur_in, k, &corrs);
      if (Ransac(corrs, opt.relocalise_ransac_iterations(), &rng, &X_CO, &inliers, within) &&
          static_cast<int>(inliers.size()) >= opt.relocalise_min_inliers()) {
        why = solve(&X_CO);
        if (why == LostReason::kNone && !plausible(X_CO)) why = LostReason::kLargeResidual;
        relocalised = relocalised || why == LostReason::kNone;
      }
    }
  }
  // (Computed for every frame that passed so far, for the trace; it decides relocalised ones.)
  if (why == LostReason::kNone && opt.relocalise_min_view_agreement() > 0) {
    r.view_agreement = ViewAgreement(img, in.camera, X_CO);
  }
  if (why == LostReason::kNone && (relocalised || lost) &&
      opt.relocalise_min_view_agreement() > 0) {
    if (r.view_agreement < opt.relocalise_min_view_agreement()) {
      ++stats->relocalisations_refused;
      r.view_refused = true;
      r.X_CO_refused = X_CO;
      why = LostReason::kLargeResidual;
    }
  }
  if (why != LostReason::kNone) return finish_lost(why);

  r.status = relocalised || lost ? TrackStatus::kRecovered : TrackStatus::kTracking;
  if (r.status == TrackStatus::kRecovered) ++stats->relocalisations;
  r.update_magnitude = Se3LogNorm(X_CO_prev.inverse() * X_CO);
  lost = false;
  frames_since_tracked = 0;
  r.X_CO = X_CO;
  MaybeAddKeyframe(img, &cur, &r, stats);
  if (r.pool_keyframe_added) {
    // The joint optimisation moved the new keyframe (this frame) too.
    r.X_CO = pool.back().T_OC.inverse();
    cur.T_OC = pool.back().T_OC;
  }
  have_velocity = have_prev && r.status == TrackStatus::kTracking;
  X_CO_prev2 = X_CO_prev;
  X_CO_prev = r.X_CO;
  prev = std::move(cur);
  have_prev = true;
  if (!r.pool_keyframe_added && opt.pool_join_frames() == 0 && pool_job.active) {
    // A slice of the pending pool optimisation (pool_iterations_per_frame). When it ends an
    // outer iteration the pool moves; this frame (the next one's reference) moves with the
    // newest keyframe, which it is nearest to, so that the two stay consistent.
    const double ts = ThreadCpuMs();
    const Iso3 before = pool.back().T_OC;
    StepPoolJob(opt.pool_iterations_per_frame());
    const Iso3 E = pool.back().T_OC * before.inverse();
    prev.T_OC = E * prev.T_OC;
    X_CO_prev = prev.T_OC.inverse();
    X_CO_prev2 = (E * X_CO_prev2.inverse()).inverse();
    r.X_CO = X_CO_prev;
    r.pool_optimisation_ms = ThreadCpuMs() - ts;
  }
  r.pool_keyframes = static_cast<int>(pool.size());
  return r;
}

FeatureTracker::FeatureTracker(const config::FeatureTrackerOptions& options)
    : impl_(std::make_unique<Impl>(options)) {}

FeatureTracker::~FeatureTracker() = default;

TrackResult FeatureTracker::Track(const TrackerInput& input) {
  TrackResult r = impl_->Track(input, &stats_);
  stats_.pool_updates_refused = impl_->pool_updates_refused;
  return r;
}

void FeatureTracker::Reset() { impl_->Reset(); }

int FeatureTracker::pool_size() const { return static_cast<int>(impl_->pool.size()); }

std::vector<FeatureTracker::PoolKeyframe> FeatureTracker::pool_keyframes() const {
  std::vector<PoolKeyframe> out;
  for (const View& k : impl_->pool) out.push_back({k.frame, k.T_OC.inverse()});
  return out;
}

}  // namespace aurora::tracker
