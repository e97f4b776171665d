#include "services/camera/core/dataset_check.h"

#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>

#include "common/config/config_loader.h"
#include "common/geometry/angles.h"
#include "common/image/png.h"
#include "services/camera/core/dataset_source.h"

namespace aurora::camera {
namespace {

bool IsDir(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string Extension(const std::string& name) {
  const size_t dot = name.rfind('.');
  return dot == std::string::npos ? "" : Lower(name.substr(dot));
}

std::string Stem(const std::string& name) { return name.substr(0, name.rfind('.')); }

std::string Size(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

[[noreturn]] void Refuse(const std::string& what) { throw config::ConfigError(what); }

// What an image file's header says (no pixels decoded).
struct ImageHeader {
  int width = 0, height = 0;
  int bit_depth = 8;  // per sample
  int channels = 0;
  bool png = false;
};

uint32_t BigEndian32(const unsigned char* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3];
}

// PNG: the signature and IHDR. JPEG: the markers up to the first start-of-frame.
// @throws config::ConfigError naming `path` when the file is not a readable PNG or JPEG.
ImageHeader ReadHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Refuse(path + ": cannot be read");
  unsigned char b[33] = {};
  in.read(reinterpret_cast<char*>(b), 2);
  if (in.gcount() == 2 && b[0] == 0x89 && b[1] == 'P') {
    in.read(reinterpret_cast<char*>(b + 2), 31);
    static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (in.gcount() != 31 || !std::equal(kSignature, kSignature + 8, b) ||
        std::string(reinterpret_cast<char*>(b + 12), 4) != "IHDR") {
      Refuse(path + ": not a readable PNG (bad signature or header; truncated?)");
    }
    ImageHeader h;
    h.png = true;
    h.width = static_cast<int>(BigEndian32(b + 16));
    h.height = static_cast<int>(BigEndian32(b + 20));
    h.bit_depth = b[24];
    static const std::map<int, int> kChannels = {{0, 1}, {2, 3}, {3, 1}, {4, 2}, {6, 4}};
    const auto c = kChannels.find(b[25]);
    if (c == kChannels.end()) Refuse(path + ": not a readable PNG (unknown colour type)");
    h.channels = c->second;
    return h;
  }
  if (in.gcount() == 2 && b[0] == 0xff && b[1] == 0xd8) {
    // Segments: FF marker, 2-byte length (including itself); SOFn holds the size.
    for (;;) {
      unsigned char m[2];
      if (!in.read(reinterpret_cast<char*>(m), 2) || m[0] != 0xff) break;
      if (m[1] == 0xff) {  // fill byte
        in.seekg(-1, std::ios::cur);
        continue;
      }
      if (m[1] == 0xd8 || (m[1] >= 0xd0 && m[1] <= 0xd7) || m[1] == 0x01) continue;
      unsigned char len[2];
      if (!in.read(reinterpret_cast<char*>(len), 2)) break;
      const int length = (len[0] << 8) | len[1];
      if (length < 2) break;
      const bool sof = m[1] >= 0xc0 && m[1] <= 0xcf && m[1] != 0xc4 && m[1] != 0xc8 && m[1] != 0xcc;
      if (sof) {
        unsigned char f[6];
        if (!in.read(reinterpret_cast<char*>(f), 6)) break;
        ImageHeader h;
        h.bit_depth = f[0];
        h.height = (f[1] << 8) | f[2];
        h.width = (f[3] << 8) | f[4];
        h.channels = f[5];
        return h;
      }
      in.seekg(length - 2, std::ios::cur);
    }
    Refuse(path + ": not a readable JPEG (no frame header; truncated?)");
  }
  Refuse(path + ": neither a PNG nor a JPEG");
}

std::vector<std::string> AllFiles(const std::string& dir) {
  std::vector<std::string> names;
  DIR* d = opendir(dir.c_str());
  if (d == nullptr) return names;
  while (dirent* e = readdir(d)) {
    const std::string n = e->d_name;
    if (!n.empty() && n[0] != '.') names.push_back(n);
  }
  closedir(d);
  std::sort(names.begin(), names.end());
  return names;
}

// Depth must be 16-bit PNG in depth_scale_m units; name the usual mistakes.
void CheckDepthHeader(const std::string& path, const ImageHeader& h) {
  if (h.png && h.bit_depth == 16 && h.channels == 1) return;
  std::string why;
  if (!h.png) {
    why = "a JPEG (lossy, 8-bit)";
  } else if (h.bit_depth == 8 && h.channels == 4) {
    why = "8-bit RGBA, 32 bits a pixel: float depth packed into a PNG?";
  } else {
    why = std::to_string(h.bit_depth) + "-bit with " + std::to_string(h.channels) + " channel" +
          (h.channels == 1 ? "" : "s");
  }
  Refuse(path + ": depth is " + why +
         "; it must be a 16-bit single-channel PNG in millimetres (uint16 = round(1000 * metres))");
}

// The first frame of rgb/ with no file of its name in `sub`/.
void RefuseMissing(const std::string& folder, const std::string& sub,
                   const std::vector<std::string>& names, const std::vector<std::string>& rgb,
                   const std::string& what) {
  std::map<std::string, std::string> by_stem;
  for (const std::string& n : names) by_stem[Stem(n)] = n;
  for (const std::string& r : rgb) {
    if (!by_stem.count(Stem(r))) {
      Refuse(folder + "/" + sub + "/" + Stem(r) + ".png: missing (rgb/" + r + " has no " + what +
             ")");
    }
  }
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t k = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

std::string Metres(double m) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.3g m", m);
  return b;
}

}  // namespace

DatasetSummary CheckDataset(const std::string& folder, const DatasetCheckOptions& options) {
  if (!IsDir(folder)) Refuse(folder + ": dataset folder does not exist");
  // Float depth in another format is the commonest mistake (BundleTrack issues #23, #55).
  const std::string depth_dir = folder + "/depth";
  for (const std::string& n : AllFiles(depth_dir)) {
    const std::string ext = Extension(n);
    if (ext != ".png") {
      Refuse(depth_dir + "/" + n + ": depth is not a PNG (" + (ext.empty() ? "no extension" : ext) +
             "; float metres in TIFF/EXR/NPY are a common mistake): it must be a 16-bit "
             "single-channel PNG in millimetres (uint16 = round(1000 * metres))");
    }
  }
  const bool has_masks = IsDir(folder + "/masks");
  if (options.require_masks && !has_masks) {
    Refuse(folder +
           ": no masks/ folder; the tracker needs the object's mask of every frame "
           "(masks/, 8-bit PNG, same names as rgb/, non-zero = object)");
  }
  config::DatasetOptions source_options;
  source_options.set_depth_scale_m(options.depth_scale_m);
  // A broken layout (no rgb/ or depth/, no cam_K.txt): DatasetSource's own message.
  if (!IsDir(folder + "/rgb") || !IsDir(depth_dir)) DatasetSource(folder, source_options);
  const std::vector<std::string> rgb = ListDatasetImages(folder + "/rgb");
  const std::vector<std::string> depth = ListDatasetImages(depth_dir);
  const std::vector<std::string> masks =
      has_masks ? ListDatasetImages(folder + "/masks") : std::vector<std::string>();
  // A missing file by name, before DatasetSource counts them.
  RefuseMissing(folder, "depth", depth, rgb, "depth image");
  if (has_masks) RefuseMissing(folder, "masks", masks, rgb, "mask");
  DatasetSummary summary;
  summary.has_masks = has_masks;
  // Every file's header, before any decoding: sizes, formats.
  if (rgb.empty()) Refuse(folder + "/rgb: no images");
  const ImageHeader first = ReadHeader(folder + "/rgb/" + rgb[0]);
  for (size_t i = 0; i < rgb.size(); ++i) {
    const auto check = [&](const std::string& sub, const std::string& name) {
      const std::string path = folder + "/" + sub + "/" + name;
      const ImageHeader h = ReadHeader(path);
      if (sub == "depth") CheckDepthHeader(path, h);
      if (sub == "masks" && h.bit_depth != 8 && h.bit_depth != 1) {
        Refuse(path + ": a mask must be 8-bit (non-zero = object), this one is " +
               std::to_string(h.bit_depth) + "-bit");
      }
      if (h.width != first.width || h.height != first.height) {
        Refuse(path + ": " + Size(h.width, h.height) + ", but rgb/" + rgb[0] + " is " +
               Size(first.width, first.height) + " (every image of a sequence has one size)");
      }
    };
    check("rgb", rgb[i]);
    if (i < depth.size()) check("depth", depth[i]);
    if (i < masks.size()) check("masks", masks[i]);
  }
  // Intrinsics against the images.
  const std::string cam_k = folder + "/cam_K.txt";
  config::CameraModel k = ReadCamK(cam_k);
  k.width_px = first.width;
  k.height_px = first.height;
  const double w = k.width_px, h = k.height_px;
  char pp[96];
  std::snprintf(pp, sizeof(pp), "principal point (%.1f, %.1f)", k.cx_px, k.cy_px);
  if (k.cx_px <= 0 || k.cy_px <= 0 || k.cx_px >= w || k.cy_px >= h) {
    Refuse(cam_k + ": the " + std::string(pp) + " lies outside the " +
           Size(k.width_px, k.height_px) + " images");
  }
  if (std::abs(k.cx_px - w / 2) > options.max_principal_point_offset * w ||
      std::abs(k.cy_px - h / 2) > options.max_principal_point_offset * h) {
    Refuse(cam_k + ": the " + std::string(pp) + " is far from the centre of the " +
           Size(k.width_px, k.height_px) + " images (more than " +
           std::to_string(static_cast<int>(100 * options.max_principal_point_offset)) +
           " % of the size): intrinsics of another resolution?");
  }
  const double fov_deg = geometry::RadToDeg(2 * std::atan(w / (2 * k.fx_px)));
  if (fov_deg < options.min_fov_deg || fov_deg > options.max_fov_deg ||
      std::abs(k.fx_px / k.fy_px - 1) > 0.2) {
    char b[160];
    std::snprintf(b, sizeof(b), "fx %.1f, fy %.1f give a %.1f deg horizontal field of view",
                  k.fx_px, k.fy_px, fov_deg);
    Refuse(cam_k + ": " + b + " on " + Size(k.width_px, k.height_px) + " images (expected " +
           std::to_string(static_cast<int>(options.min_fov_deg)) + ".." +
           std::to_string(static_cast<int>(options.max_fov_deg)) +
           " deg and fx close to fy): intrinsics of another resolution?");
  }

  DatasetSource source(folder, source_options);  // counts, names, the first frame
  summary.camera = source.camera();
  for (const std::string& r : rgb) summary.stems.push_back(Stem(r));

  // The first frame's depth on the object: its unit.
  CameraFrame f;
  if (!source.Next(0, std::nullopt, 0, &f)) Refuse(folder + ": no first frame");
  const std::string depth_path = depth_dir + "/" + depth[0];
  std::vector<double> z;
  int mask_px = 0;
  for (size_t i = 0; i < f.depth.data.size(); ++i) {
    const bool on = !f.mask || f.mask->data[i] != 0;
    mask_px += on ? 1 : 0;
    if (on && f.depth.data[i] != 0) z.push_back(1e-3 * f.depth.data[i]);  // the wire's mm
  }
  if (f.mask && mask_px == 0) {
    Refuse(folder + "/masks/" + masks[0] +
           ": the first frame's mask is empty (the tracker starts "
           "from it)");
  }
  if (z.empty()) {
    Refuse(depth_path + ": no valid depth " + (f.mask ? "inside the first mask" : "at all"));
  }
  summary.first_object_depth_m = Median(z);
  const std::string where = f.mask ? "inside the mask" : "over the frame";
  if (summary.first_object_depth_m < options.min_object_depth_m) {
    Refuse(depth_path + ": the median depth " + where + " is " +
           Metres(summary.first_object_depth_m) + ", nearer than " +
           Metres(options.min_object_depth_m) + ": depth in metres or centimetres? It is read as " +
           Metres(options.depth_scale_m) + " a count (uint16 = round(1000 * metres))");
  }
  if (summary.first_object_depth_m > options.max_object_depth_m) {
    Refuse(depth_path + ": the median depth " + where + " is " +
           Metres(summary.first_object_depth_m) + ", farther than " +
           Metres(options.max_object_depth_m) + ": depth in a finer unit than " +
           Metres(options.depth_scale_m) + " a count (e.g. 0.1 mm)?");
  }
  return summary;
}

}  // namespace aurora::camera
