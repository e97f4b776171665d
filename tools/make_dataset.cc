// aurora-make-dataset --object NAME|PATH --seconds S [--axes z,x] --out DIR: a sim sequence as
// a YCBInEOAT-layout folder (eval/sim_dataset.h), the input of `aurora track`.
#include <cstdio>
#include <sstream>
#include <string>

#include "common/config/config_loader.h"
#include "common/config/rig_calibration.h"
#include "eval/sim_dataset.h"
#include "tools/flags.h"

int main(int argc, char** argv) {
  using namespace aurora;
  tracker::simseq::SimSequenceOptions so;
  std::string out, axes = "z,x";
  std::string config_dir = AURORA_CONFIG_DIR_FOR_TOOLS;
  double seconds = 3;
  CLI::App app{
      "A sim sequence written as a YCBInEOAT-layout folder (rgb/, depth/, masks/, "
      "cam_K.txt, annotated_poses/, model.ply).",
      "aurora-make-dataset"};
  app.add_option("--object", so.object, "a built-in object or a mesh file")->required();
  app.add_option("--seconds", seconds, "length, split evenly over the axes")
      ->check(tools::Positive())
      ->capture_default_str();
  app.add_option("--axes", axes, "rotation axes in turn: z (+z), x (-x), y (-y)")
      ->capture_default_str();
  app.add_option("--rotation-deg-s", so.motion.rotation_rate_deg_s, "rotation rate")
      ->check(tools::Positive())
      ->capture_default_str();
  app.add_option("--seed", so.seed, "the renderer's noise and the slip")->capture_default_str();
  app.add_option("--slip-rate-hz", so.motion.slip_rate_hz, "rate of larger slips")
      ->check(tools::NonNegative());
  app.add_option("--slip-rotation-deg", so.motion.slip_rotation_deg, "size of a slip's rotation")
      ->check(tools::NonNegative());
  app.add_option("--slip-translation-mm", so.motion.slip_translation_mm,
                 "size of a slip's translation")
      ->check(tools::NonNegative());
  app.add_flag("--textureless", so.uniform_albedo, "uniform albedo");
  app.add_option("--config-dir", config_dir, "where rig_calibration.pbtxt is");
  app.add_option("--out", out, "the new folder")->required();
  if (const auto code = tools::ParseFlags(app, argc, argv)) return *code;
  std::vector<sim::Axis> axis_list;
  std::stringstream ss(axes);
  for (std::string a; std::getline(ss, a, ',');) {
    if (a == "z") {
      axis_list.push_back(sim::Axis::kPosZ);
    } else if (a == "x") {
      axis_list.push_back(sim::Axis::kNegX);
    } else if (a == "y") {
      axis_list.push_back(sim::Axis::kNegY);
    } else {
      std::fprintf(stderr, "aurora-make-dataset: --axes: '%s' is not z, x or y\n", a.c_str());
      return 2;
    }
  }
  if (axis_list.empty()) {
    std::fprintf(stderr, "aurora-make-dataset: --axes: no axis\n");
    return 2;
  }
  so.segments.clear();
  for (const sim::Axis a : axis_list) {
    so.segments.push_back({a, seconds / static_cast<double>(axis_list.size())});
  }
  try {
    const config::Rig rig = config::LoadRig(config_dir + "/rig_calibration.pbtxt");
    const int frames = eval::WriteSimDataset(rig, so, out);
    std::printf("%s: %d frames of %s (axes %s, %.1f s), %dx%d\n", out.c_str(), frames,
                so.object.c_str(), axes.c_str(), seconds, rig.camera.width_px,
                rig.camera.height_px);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aurora-make-dataset: %s\n", e.what());
    return 1;
  }
  return 0;
}
