#include "services/viewer/core/foxglove_messages.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/geometry/angles.h"

namespace aurora::viewer {
namespace {

void SetTime(int64_t utime, google::protobuf::Timestamp* t) {
  int64_t seconds = utime / 1000000;
  int64_t micros = utime % 1000000;
  if (micros < 0) {
    micros += 1000000;
    --seconds;
  }
  t->set_seconds(seconds);
  t->set_nanos(static_cast<int32_t>(micros * 1000));
}

void SetVector(const Eigen::Vector3d& v, foxglove::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

void SetQuaternion(const Eigen::Quaterniond& q, foxglove::Quaternion* out) {
  out->set_x(q.x());
  out->set_y(q.y());
  out->set_z(q.z());
  out->set_w(q.w());
}

void SetColor(const std::array<double, 3>& rgb, double alpha, foxglove::Color* out) {
  out->set_r(rgb[0]);
  out->set_g(rgb[1]);
  out->set_b(rgb[2]);
  out->set_a(alpha);
}

void SetPose(const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation,
             foxglove::Pose* out) {
  SetVector(position, out->mutable_position());
  SetQuaternion(orientation, out->mutable_orientation());
}

// Foxglove's arrows point along their pose's +x axis.
Eigen::Quaterniond XAxisTo(const Eigen::Vector3d& dir) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), dir.normalized());
}

void AddField(const char* name, uint32_t offset, foxglove::PackedElementField::NumericType type,
              foxglove::PointCloud* cloud) {
  foxglove::PackedElementField* f = cloud->add_fields();
  f->set_name(name);
  f->set_offset(offset);
  f->set_type(type);
}

void PutFloat(float v, char* at) { std::memcpy(at, &v, 4); }  // little-endian hosts only

}  // namespace

std::array<double, 3> ScoreColor(double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0);
  static constexpr std::array<std::array<double, 3>, 5> kStops = {
      {{0.1, 0.2, 0.9}, {0.0, 0.8, 0.9}, {0.1, 0.85, 0.2}, {0.95, 0.85, 0.1}, {0.95, 0.1, 0.1}}};
  const double x = t * (kStops.size() - 1);
  const size_t i = std::min(static_cast<size_t>(x), kStops.size() - 2);
  const double w = x - static_cast<double>(i);
  std::array<double, 3> c{};
  for (int k = 0; k < 3; ++k) c[k] = (1 - w) * kStops[i][k] + w * kStops[i + 1][k];
  return c;
}

foxglove::CompressedImage MakeCompressedImage(int64_t utime, const std::string& frame_id,
                                              const std::string& format, const std::string& data) {
  foxglove::CompressedImage m;
  SetTime(utime, m.mutable_timestamp());
  m.set_frame_id(frame_id);
  m.set_format(format);
  m.set_data(data);
  return m;
}

foxglove::FrameTransform MakeFrameTransform(int64_t utime, const std::string& parent,
                                            const std::string& child,
                                            const Eigen::Isometry3d& X_parent_child) {
  foxglove::FrameTransform m;
  SetTime(utime, m.mutable_timestamp());
  m.set_parent_frame_id(parent);
  m.set_child_frame_id(child);
  SetVector(X_parent_child.translation(), m.mutable_translation());
  SetQuaternion(Eigen::Quaterniond(X_parent_child.linear()).normalized(), m.mutable_rotation());
  return m;
}

foxglove::PointCloud MakePointCloud(int64_t utime, const std::string& frame_id,
                                    const std::vector<Eigen::Vector3f>& points,
                                    const std::vector<std::array<uint8_t, 3>>& rgb) {
  constexpr uint32_t kStride = 16;
  foxglove::PointCloud m;
  SetTime(utime, m.mutable_timestamp());
  m.set_frame_id(frame_id);
  SetPose(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), m.mutable_pose());
  m.set_point_stride(kStride);
  AddField("x", 0, foxglove::PackedElementField::FLOAT32, &m);
  AddField("y", 4, foxglove::PackedElementField::FLOAT32, &m);
  AddField("z", 8, foxglove::PackedElementField::FLOAT32, &m);
  AddField("red", 12, foxglove::PackedElementField::UINT8, &m);
  AddField("green", 13, foxglove::PackedElementField::UINT8, &m);
  AddField("blue", 14, foxglove::PackedElementField::UINT8, &m);
  AddField("alpha", 15, foxglove::PackedElementField::UINT8, &m);
  const bool coloured = rgb.size() == points.size();
  float z_min = 0, z_max = 0;
  if (!coloured && !points.empty()) {
    z_min = z_max = points[0].z();
    for (const Eigen::Vector3f& p : points) {
      z_min = std::min(z_min, p.z());
      z_max = std::max(z_max, p.z());
    }
  }
  std::string data(points.size() * kStride, '\0');
  for (size_t i = 0; i < points.size(); ++i) {
    char* at = &data[i * kStride];
    PutFloat(points[i].x(), at);
    PutFloat(points[i].y(), at + 4);
    PutFloat(points[i].z(), at + 8);
    std::array<uint8_t, 3> c{};
    if (coloured) {
      c = rgb[i];
    } else {
      const double t = z_max > z_min ? (points[i].z() - z_min) / (z_max - z_min) : 0.5;
      const auto f = ScoreColor(t);
      for (int k = 0; k < 3; ++k) c[k] = static_cast<uint8_t>(std::lround(255 * f[k]));
    }
    at[12] = static_cast<char>(c[0]);
    at[13] = static_cast<char>(c[1]);
    at[14] = static_cast<char>(c[2]);
    at[15] = static_cast<char>(255);
  }
  m.set_data(std::move(data));
  return m;
}

foxglove::SceneUpdate MakeUncertaintyScene(int64_t utime, const UncertaintyField& field,
                                           bool has_axis, const Eigen::Vector3d& axis_W,
                                           const Eigen::Vector3d& axis_origin_W) {
  foxglove::SceneUpdate m;
  foxglove::SceneEntity* e = m.add_entities();
  SetTime(utime, e->mutable_timestamp());
  e->set_frame_id(kFrameO);
  e->set_id("uncertainty");
  foxglove::KeyValuePair* kv = e->add_metadata();
  kv->set_key("step");
  kv->set_value(std::to_string(field.step));

  const double R = 1.3 * field.r_m;  // outside the cloud, so the balls do not hide it
  float max_score = 0;
  for (float s : field.score) max_score = std::max(max_score, s);
  // Balls a third of their spacing on the sphere (N directions cover 4 pi R^2): the cloud shows
  // through.
  const double n = std::max<double>(1.0, static_cast<double>(field.u_O.size()));
  const double ball_m = 0.35 * std::sqrt(4 * geometry::kPi / n) * R;
  for (size_t i = 0; i < field.u_O.size() && i < field.score.size(); ++i) {
    foxglove::SpherePrimitive* s = e->add_spheres();
    SetPose(field.c_O + R * field.u_O[i].cast<double>(), Eigen::Quaterniond::Identity(),
            s->mutable_pose());
    SetVector(Eigen::Vector3d::Constant(ball_m), s->mutable_size());
    const double t = max_score > 0 ? field.score[i] / max_score : 0.0;
    SetColor(ScoreColor(t), 0.35 + 0.65 * t, s->mutable_color());
  }
  if (field.nbv_dir_O.squaredNorm() > 0) {
    foxglove::ArrowPrimitive* a = e->add_arrows();
    const Eigen::Vector3d u = field.nbv_dir_O.normalized();
    SetPose(field.c_O + R * u, XAxisTo(u), a->mutable_pose());
    a->set_shaft_length(0.6 * R);
    a->set_shaft_diameter(0.08 * R);
    a->set_head_length(0.3 * R);
    a->set_head_diameter(0.2 * R);
    SetColor({1.0, 0.1, 0.1}, 1.0, a->mutable_color());
  }
  if (has_axis && axis_W.squaredNorm() > 0) {
    foxglove::SceneEntity* act = m.add_entities();
    SetTime(utime, act->mutable_timestamp());
    act->set_frame_id(kFrameW);
    act->set_id("action");
    foxglove::ArrowPrimitive* a = act->add_arrows();
    const double len = std::max(0.03, 2.0 * field.r_m);
    SetPose(axis_origin_W, XAxisTo(axis_W), a->mutable_pose());
    a->set_shaft_length(0.7 * len);
    a->set_shaft_diameter(0.06 * len);
    a->set_head_length(0.3 * len);
    a->set_head_diameter(0.15 * len);
    SetColor({1.0, 0.6, 0.0}, 1.0, a->mutable_color());
  }
  return m;
}

foxglove::SceneUpdate MakeMeshScene(int64_t utime, const std::string& frame_id,
                                    const std::vector<Eigen::Vector3f>& vertices,
                                    const std::vector<std::array<int32_t, 3>>& triangles) {
  foxglove::SceneUpdate m;
  foxglove::SceneEntity* e = m.add_entities();
  SetTime(utime, e->mutable_timestamp());
  e->set_frame_id(frame_id);
  e->set_id("mesh");
  foxglove::TriangleListPrimitive* t = e->add_triangles();
  SetPose(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), t->mutable_pose());
  SetColor({0.75, 0.75, 0.8}, 1.0, t->mutable_color());
  for (const Eigen::Vector3f& v : vertices) {
    foxglove::Point3* p = t->add_points();
    p->set_x(v.x());
    p->set_y(v.y());
    p->set_z(v.z());
  }
  const int32_t n = static_cast<int32_t>(vertices.size());
  for (const auto& tri : triangles) {
    if (tri[0] < 0 || tri[1] < 0 || tri[2] < 0 || tri[0] >= n || tri[1] >= n || tri[2] >= n)
      continue;
    for (int k = 0; k < 3; ++k) t->add_indices(static_cast<uint32_t>(tri[k]));
  }
  return m;
}

foxglove::Log MakeLog(int64_t utime, foxglove::Log::Level level, const std::string& name,
                      const std::string& message) {
  foxglove::Log m;
  SetTime(utime, m.mutable_timestamp());
  m.set_level(level);
  m.set_name(name);
  m.set_message(message);
  return m;
}

}  // namespace aurora::viewer
