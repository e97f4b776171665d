// aurora-render-views OUT_DIR [--full]: renders each built-in object held by
// the simulated hand, through the shipped rig calibration, and writes
// OUT_DIR/<object>_color.png, _depth.png (colour-mapped, invalid = black) and _mask.png.
// The images in docs/ come from this tool.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "common/bus/allocator_tuning.h"
#include "common/config/rig_calibration.h"
#include "common/image/png.h"
#include "common/mesh/object_library.h"
#include "common/sim/hand_model.h"
#include "common/sim/sim_scene.h"
#include "services/camera/core/sim_renderer.h"
#include "tools/flags.h"

namespace {

// A perceptual-ish blue-to-yellow ramp ("turbo"-like) for depth in [near, far].
void ColourMap(double s, uint8_t* rgb) {
  s = std::clamp(s, 0.0, 1.0);
  const double r = std::clamp(1.5 - std::abs(4.0 * s - 3.0), 0.0, 1.0);
  const double g = std::clamp(1.5 - std::abs(4.0 * s - 2.0), 0.0, 1.0);
  const double b = std::clamp(1.5 - std::abs(4.0 * s - 1.0), 0.0, 1.0);
  rgb[0] = static_cast<uint8_t>(255 * r);
  rgb[1] = static_cast<uint8_t>(255 * g);
  rgb[2] = static_cast<uint8_t>(255 * b);
}

// The part of the image around the object, so that a few-cm object is visible in the README.
aurora::camera::PixelRect Crop(const aurora::camera::SimFrame& f, int w, int h) {
  int u0 = w, v0 = h, u1 = 0, v1 = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      if (f.mask.data[static_cast<size_t>(v) * w + u]) {
        u0 = std::min(u0, u);
        v0 = std::min(v0, v);
        u1 = std::max(u1, u + 1);
        v1 = std::max(v1, v + 1);
      }
    }
  }
  const int cu = (u0 + u1) / 2, cv = (v0 + v1) / 2, half = 80;
  aurora::camera::PixelRect r;
  r.u0 = std::clamp(cu - half, 0, w - 2 * half);
  r.v0 = std::clamp(cv - half, 0, h - 2 * half);
  r.u1 = r.u0 + 2 * half;
  r.v1 = r.v0 + 2 * half;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  bool full = false;
  CLI::App app{"Renders each built-in object held by the simulated hand: colour, depth and mask.",
               "aurora-render-views"};
  app.add_option("OUT_DIR", out, "where the PNGs go")->required();
  app.add_flag("--full", full, "the whole image (default: a crop around the object)");
  if (const auto code = aurora::tools::ParseFlags(app, argc, argv)) return *code;
  aurora::bus::KeepLargeBuffersInHeap();
  mkdir(out.c_str(), 0755);
  const aurora::config::Rig rig =
      aurora::config::LoadRig(std::string(AURORA_CONFIG_DIR_FOR_TOOLS) + "/rig_calibration.pbtxt");
  aurora::config::SimCameraOptions options;
  options.set_sim_scene_file("unused");
  for (const std::string& name : aurora::mesh::KnownObjectNames()) {
    const aurora::mesh::ObjectModel object = aurora::mesh::MakeObject(name);
    const aurora::sim::HandModel hand(aurora::sim::BoundingRadius(object.mesh));
    aurora::camera::SimRenderer renderer(rig, object, hand, options);
    Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
    X_WO.linear() = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
    X_WO.translation() = hand.ObjectCenter_W();
    aurora::camera::SimFrame f;
    renderer.Render(X_WO, hand.GaitJoints(aurora::sim::Axis::kPosZ, 1.0), 7, &f);

    const int w = rig.camera.width_px, h = rig.camera.height_px;
    const aurora::camera::PixelRect r =
        full ? aurora::camera::PixelRect{0, 0, w, h} : Crop(f, w, h);
    const int cw = r.u1 - r.u0, ch = r.v1 - r.v0;
    aurora::image::Rgb8 colour{cw, ch, std::vector<uint8_t>(static_cast<size_t>(cw) * ch * 3)};
    aurora::image::Rgb8 depth{cw, ch, std::vector<uint8_t>(static_cast<size_t>(cw) * ch * 3)};
    aurora::image::Mask8 mask{cw, ch, std::vector<uint8_t>(static_cast<size_t>(cw) * ch)};
    const double near_m = f.X_CO.translation().z() - 0.06, far_m = f.X_CO.translation().z() + 0.06;
    for (int v = 0; v < ch; ++v) {
      for (int u = 0; u < cw; ++u) {
        const size_t src = static_cast<size_t>(v + r.v0) * w + (u + r.u0);
        const size_t dst = static_cast<size_t>(v) * cw + u;
        for (int k = 0; k < 3; ++k) colour.data[3 * dst + k] = f.color.data[3 * src + k];
        const uint16_t mm = f.depth.data[src];
        if (mm == 0) {
          depth.data[3 * dst] = depth.data[3 * dst + 1] = depth.data[3 * dst + 2] = 0;
        } else {
          ColourMap((mm / 1000.0 - near_m) / (far_m - near_m), &depth.data[3 * dst]);
        }
        mask.data[dst] = f.mask.data[src];
      }
    }
    aurora::image::WritePngRgb(out + "/" + name + "_color.png", colour);
    aurora::image::WritePngRgb(out + "/" + name + "_depth.png", depth);
    aurora::image::WritePngMask(out + "/" + name + "_mask.png", mask);
    std::printf("%s: %zu triangles, crop %dx%d at (%d,%d)\n", name.c_str(),
                object.mesh.triangles.size(), cw, ch, r.u0, r.v0);
  }
  return 0;
}
