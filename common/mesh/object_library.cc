#include "common/mesh/object_library.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <utility>

#include "common/geometry/angles.h"
#include "common/mesh/mesh_io.h"

namespace aurora::mesh {
namespace {

using geometry::kPi;
using geometry::kTwoPi;

// ---------------------------------------------------------------------------------------
// Builders. Each returns one closed, manifold surface with outward (counter-clockwise)
// triangles; the object definitions below only choose their parameters.

// The outer faces of a union of grid cells: every face between an occupied and an empty
// cell becomes two triangles, and grid points are shared, so the union is one watertight
// surface (never overlapping boxes). `n` cells of `cell_m` per axis, centred on the origin.
// The shapes used here never touch along only an edge or a corner, so it is manifold too.
TriangleMesh CellUnion(const Eigen::Vector3i& n, double cell_m,
                       const std::function<bool(int, int, int)>& occupied) {
  auto filled = [&](const Eigen::Vector3i& c) {
    return (c.array() >= 0).all() && (c.array() < n.array()).all() && occupied(c[0], c[1], c[2]);
  };
  TriangleMesh mesh;
  std::vector<int> index_of((n[0] + 1) * (n[1] + 1) * (n[2] + 1), -1);
  auto vertex = [&](const Eigen::Vector3i& g) {
    int& index = index_of[g[0] + (n[0] + 1) * (g[1] + (n[1] + 1) * g[2])];
    if (index < 0) {
      index = static_cast<int>(mesh.vertices.size());
      mesh.vertices.push_back((cell_m * (g.cast<double>() - 0.5 * n.cast<double>())).cast<float>());
    }
    return index;
  };
  for (int k = 0; k < n[2]; ++k) {
    for (int j = 0; j < n[1]; ++j) {
      for (int i = 0; i < n[0]; ++i) {
        const Eigen::Vector3i c(i, j, k);
        if (!filled(c)) continue;
        for (int d = 0; d < 3; ++d) {
          for (int s : {-1, 1}) {
            if (filled(c + s * Eigen::Vector3i::Unit(d))) continue;
            // The face's corners: u × v = d, so (0, u, u+v, v) is counter-clockwise seen
            // from +d; reversed for the face that looks along -d.
            const Eigen::Vector3i eu = Eigen::Vector3i::Unit((d + 1) % 3);
            const Eigen::Vector3i ev = Eigen::Vector3i::Unit((d + 2) % 3);
            Eigen::Vector3i base = c;
            if (s > 0) base[d] += 1;
            const int p0 = vertex(base), p1 = vertex(base + eu), p2 = vertex(base + eu + ev),
                      p3 = vertex(base + ev);
            if (s > 0) {
              mesh.triangles.emplace_back(p0, p1, p2);
              mesh.triangles.emplace_back(p0, p2, p3);
            } else {
              mesh.triangles.emplace_back(p0, p2, p1);
              mesh.triangles.emplace_back(p0, p3, p2);
            }
          }
        }
      }
    }
  }
  return mesh;
}

// The convex solid {x : n_i·x <= d_i for all i}. Vertices are the feasible intersections
// of three planes; each face is the polygon of the vertices on its plane, fanned from its
// centroid.
struct HalfSpace {
  Eigen::Vector3d n;
  double d;
};

TriangleMesh ConvexPolyhedron(const std::vector<HalfSpace>& planes) {
  constexpr double kTol = 1e-9;
  std::vector<Eigen::Vector3d> corners;
  const int m = static_cast<int>(planes.size());
  for (int a = 0; a < m; ++a) {
    for (int b = a + 1; b < m; ++b) {
      for (int c = b + 1; c < m; ++c) {
        Eigen::Matrix3d A;
        A << planes[a].n.transpose(), planes[b].n.transpose(), planes[c].n.transpose();
        if (std::abs(A.determinant()) < 1e-12) continue;
        const Eigen::Vector3d x =
            A.lu().solve(Eigen::Vector3d(planes[a].d, planes[b].d, planes[c].d));
        const bool feasible = std::all_of(planes.begin(), planes.end(), [&](const HalfSpace& h) {
          return h.n.dot(x) <= h.d + kTol;
        });
        const bool known = std::any_of(corners.begin(), corners.end(),
                                       [&](const auto& y) { return (x - y).norm() < kTol; });
        if (feasible && !known) corners.push_back(x);
      }
    }
  }

  TriangleMesh mesh;
  for (const Eigen::Vector3d& x : corners) mesh.vertices.push_back(x.cast<float>());
  for (const HalfSpace& h : planes) {
    std::vector<int> face;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int i = 0; i < static_cast<int>(corners.size()); ++i) {
      if (std::abs(h.n.dot(corners[i]) - h.d) < kTol) {
        face.push_back(i);
        centroid += corners[i];
      }
    }
    if (face.size() < 3) continue;
    centroid /= static_cast<double>(face.size());
    // Counter-clockwise about the outward normal: sort by angle in a basis with u × v = n.
    const Eigen::Vector3d n = h.n.normalized();
    const Eigen::Vector3d u = n.unitOrthogonal();
    const Eigen::Vector3d v = n.cross(u);
    std::sort(face.begin(), face.end(), [&](int i, int j) {
      const Eigen::Vector3d pi = corners[i] - centroid, pj = corners[j] - centroid;
      return std::atan2(pi.dot(v), pi.dot(u)) < std::atan2(pj.dot(v), pj.dot(u));
    });
    const int centre = static_cast<int>(mesh.vertices.size());
    mesh.vertices.push_back(centroid.cast<float>());
    for (size_t k = 0; k < face.size(); ++k) {
      mesh.triangles.emplace_back(centre, face[k], face[(k + 1) % face.size()]);
    }
  }
  return mesh;
}

// Splits every triangle into four at its edge midpoints (shared between neighbours), so a
// closed surface stays closed and keeps its orientation.
TriangleMesh SubdivideMidpoints(const TriangleMesh& in) {
  TriangleMesh out;
  out.vertices = in.vertices;
  std::map<std::pair<int, int>, int> midpoint_of;
  auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto [it, inserted] = midpoint_of.emplace(key, static_cast<int>(out.vertices.size()));
    if (inserted) out.vertices.push_back(0.5f * (in.vertices[a] + in.vertices[b]));
    return it->second;
  };
  for (const Eigen::Vector3i& t : in.triangles) {
    const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
    out.triangles.emplace_back(t[0], ab, ca);
    out.triangles.emplace_back(ab, t[1], bc);
    out.triangles.emplace_back(ca, bc, t[2]);
    out.triangles.emplace_back(ab, bc, ca);
  }
  return out;
}

// A sphere-like grid of `rings` × `segments` vertices between two poles: ring 0 is next to
// the top pole, ring indices grow towards the bottom pole, and segment indices grow
// counter-clockwise about +z. With (ring, segment) following the direction of (e_theta,
// e_phi), the quads (r, j), (r+1, j), (r+1, j+1), (r, j+1) face outwards (e_theta × e_phi
// = e_r); at the poles they collapse into fans.
TriangleMesh PolarGrid(int rings, int segments, const Eigen::Vector3d& top,
                       const Eigen::Vector3d& bottom,
                       const std::function<Eigen::Vector3d(int, int)>& ring_point) {
  TriangleMesh mesh;
  mesh.vertices.push_back(top.cast<float>());
  for (int r = 0; r < rings; ++r) {
    for (int j = 0; j < segments; ++j) mesh.vertices.push_back(ring_point(r, j).cast<float>());
  }
  const int bottom_index = static_cast<int>(mesh.vertices.size());
  mesh.vertices.push_back(bottom.cast<float>());
  auto at = [&](int r, int j) { return 1 + r * segments + j % segments; };
  for (int j = 0; j < segments; ++j) {
    mesh.triangles.emplace_back(0, at(0, j), at(0, j + 1));
    for (int r = 0; r + 1 < rings; ++r) {
      mesh.triangles.emplace_back(at(r, j), at(r + 1, j), at(r + 1, j + 1));
      mesh.triangles.emplace_back(at(r, j), at(r + 1, j + 1), at(r, j + 1));
    }
    mesh.triangles.emplace_back(at(rings - 1, j), bottom_index, at(rings - 1, j + 1));
  }
  return mesh;
}

double SmoothStep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// ---------------------------------------------------------------------------------------
// The paper's objects, at realistic sizes (metres). Flat faces on a 5 mm grid; curved ones
// with enough segments that facets are ~1-2 mm.

constexpr double kCellM = 0.005;

TriangleMesh MakeCube() {  // 5 cm
  return CellUnion({10, 10, 10}, kCellM, [](int, int, int) { return true; });
}

TriangleMesh MakeLBlock() {  // 6 × 4 × 3 cm: an L of 2 cm thick legs, extruded 3 cm
  return CellUnion({12, 8, 6}, kCellM, [](int i, int j, int) { return i < 4 || j < 4; });
}

TriangleMesh MakeCrossBlock() {  // 6 cm: three orthogonal 6 × 2 × 2 cm bars through the centre
  return CellUnion({12, 12, 12}, kCellM, [](int i, int j, int k) {
    auto central = [](int c) { return c >= 4 && c < 8; };
    return central(i) + central(j) + central(k) >= 2;
  });
}

TriangleMesh MakeCornerBlock() {  // a 5 cm cube with one corner cut off 3 cm down each edge
  constexpr double a = 0.025;
  constexpr double leg = 0.03;
  std::vector<HalfSpace> planes;
  for (int d = 0; d < 3; ++d) {
    planes.push_back({Eigen::Vector3d::Unit(d), a});
    planes.push_back({-Eigen::Vector3d::Unit(d), a});
  }
  // The plane through the three points at `leg` from the (+,+,+) corner along its edges.
  planes.push_back({Eigen::Vector3d::Ones(), 3 * a - leg});
  return SubdivideMidpoints(SubdivideMidpoints(ConvexPolyhedron(planes)));
}

TriangleMesh MakeCylinder() {  // 4 cm diameter × 6 cm, axis z
  constexpr double radius = 0.02, height = 0.06;
  constexpr int segments = 64, cap_rings = 4, side_steps = 12;
  // Rings from the top: the top cap's rings out to the rim, down the side, the bottom cap's
  // rings in towards its centre.
  std::vector<Eigen::Vector2d> profile;  // (rho, z)
  for (int k = 1; k <= cap_rings; ++k) profile.emplace_back(radius * k / cap_rings, height / 2);
  for (int m = 1; m <= side_steps; ++m) {
    profile.emplace_back(radius, height / 2 - height * m / side_steps);
  }
  for (int k = cap_rings - 1; k >= 1; --k) {
    profile.emplace_back(radius * k / cap_rings, -height / 2);
  }
  return PolarGrid(static_cast<int>(profile.size()), segments, {0, 0, height / 2},
                   {0, 0, -height / 2}, [&](int r, int j) -> Eigen::Vector3d {
                     const double phi = kTwoPi * j / segments;
                     return Eigen::Vector3d(profile[r][0] * std::cos(phi),
                                            profile[r][0] * std::sin(phi), profile[r][1]);
                   });
}

// The bell pepper's radius (about 1) in the direction (theta from +z, phi): four vertical
// lobes, stronger towards the bottom, a dimple between the bottom bumps, shoulders dipping
// towards a short stem on top. Star-shaped, so the deformed sphere stays a closed,
// outward-facing, self-intersection-free surface.
double PepperRadius(double theta, double phi) {
  const double s2 = std::sin(theta) * std::sin(theta);
  const double pole_fade = s2 / (s2 + 0.02);  // the phi terms vanish smoothly at the poles
  const double lobes =
      0.075 * (1 - 0.35 * std::cos(theta)) * pole_fade *
      (std::cos(4 * phi) + 0.25 * std::cos(2 * phi + 0.7) + 0.15 * std::cos(3 * phi + 2.0));
  const double taper = 0.06 * std::cos(theta);  // wider shoulders than bottom
  const double bottom_dimple = -0.10 * std::exp(-std::pow((kPi - theta) / 0.32, 2));
  const double shoulder_dent = -0.14 * std::exp(-std::pow(theta / 0.38, 2));
  const double stem = 0.30 * (1 - SmoothStep(0.10, 0.15, theta));
  return 1 + taper + lobes + bottom_dimple + shoulder_dent + stem;
}

TriangleMesh MakePepper() {  // ~6.5 cm
  constexpr int segments = 96;
  // Dense rings around the stem (its sides are steep), ~2.8° elsewhere.
  std::vector<double> thetas;
  for (int i = 1; i <= 20; ++i) thetas.push_back(0.25 * i / 20);
  for (int i = 1; i < 64; ++i) thetas.push_back(0.25 + (kPi - 0.25) * i / 64);
  const double scale = 0.03;
  TriangleMesh mesh =
      PolarGrid(static_cast<int>(thetas.size()), segments, {0, 0, scale * PepperRadius(0, 0)},
                {0, 0, -scale * PepperRadius(kPi, 0)}, [&](int r, int j) -> Eigen::Vector3d {
                  const double theta = thetas[r], phi = kTwoPi * j / segments;
                  const Eigen::Vector3d u(std::sin(theta) * std::cos(phi),
                                          std::sin(theta) * std::sin(phi), std::cos(theta));
                  return scale * PepperRadius(theta, phi) * u;
                });
  CenterOnBoundingBox(&mesh);
  ScaleToLargestSide(0.065, &mesh);
  return mesh;
}

struct BuiltIn {
  const char* name;
  uint32_t texture_seed;
  TriangleMesh (*make)();
};

// Order and names as in the paper.
const std::array<BuiltIn, 6>& BuiltIns() {
  static const std::array<BuiltIn, 6> kBuiltIns = {{
      {"cube", 0x1A2B3C01u, &MakeCube},
      {"corner_block", 0x2B3C4D02u, &MakeCornerBlock},
      {"l_block", 0x3C4D5E03u, &MakeLBlock},
      {"pepper", 0x4D5E6F04u, &MakePepper},
      {"cylinder", 0x5E6F7005u, &MakeCylinder},
      {"cross_block", 0x6F708106u, &MakeCrossBlock},
  }};
  return kBuiltIns;
}

// A stable seed for a user mesh: FNV-1a of the file's bytes. (It was of the path: the same
// mesh in another checkout, or given by another path, had another texture and so tracked
// differently — the held-out user meshes did not reproduce between worktrees.)
uint32_t SeedOfFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MeshError("cannot read mesh file '" + path + "'");
  uint32_t h = 2166136261u;
  char buf[65536];
  while (in.read(buf, sizeof(buf)) || in.gcount() > 0) {
    for (std::streamsize i = 0; i < in.gcount(); ++i) {
      h = (h ^ static_cast<unsigned char>(buf[i])) * 16777619u;
    }
  }
  return h;
}

}  // namespace

std::vector<std::string> KnownObjectNames() {
  std::vector<std::string> names;
  for (const BuiltIn& b : BuiltIns()) names.emplace_back(b.name);
  return names;
}

ObjectModel MakeObject(const std::string& name_or_path, double largest_side_m) {
  ObjectModel model;
  model.name = name_or_path;
  const auto& built_ins = BuiltIns();
  const auto it = std::find_if(built_ins.begin(), built_ins.end(),
                               [&](const BuiltIn& b) { return name_or_path == b.name; });
  if (it != built_ins.end()) {
    model.mesh = it->make();
    model.texture_seed = it->texture_seed;
  } else {
    std::error_code ec;
    if (!std::filesystem::exists(name_or_path, ec)) {
      std::string known;
      for (const std::string& name : KnownObjectNames()) {
        known += (known.empty() ? "" : ", ") + name;
      }
      throw MeshError(
          "unknown object '" + name_or_path +
          "': neither a built-in object nor an existing mesh file; known objects: " + known);
    }
    model.mesh = LoadMesh(name_or_path);
    model.texture_seed = SeedOfFile(name_or_path);
  }
  CenterOnBoundingBox(&model.mesh);
  if (largest_side_m > 0) ScaleToLargestSide(largest_side_m, &model.mesh);
  return model;
}

void ScaleToLargestSide(double largest_side_m, TriangleMesh* mesh) {
  if (!(largest_side_m > 0) || !std::isfinite(largest_side_m)) {
    throw MeshError("ScaleToLargestSide: largest_side_m must be positive and finite, got " +
                    std::to_string(largest_side_m));
  }
  Eigen::AlignedBox3f box;
  for (const Eigen::Vector3f& v : mesh->vertices) box.extend(v);
  const double current = box.isEmpty() ? 0.0 : box.sizes().maxCoeff();
  if (!(current > 0) || !std::isfinite(current)) {
    throw MeshError("ScaleToLargestSide: the mesh has no extent to scale");
  }
  const auto s = static_cast<float>(largest_side_m / current);
  for (Eigen::Vector3f& v : mesh->vertices) v *= s;
}

void CenterOnBoundingBox(TriangleMesh* mesh) {
  Eigen::AlignedBox3f box;
  for (const Eigen::Vector3f& v : mesh->vertices) box.extend(v);
  if (box.isEmpty()) return;
  // In double: the float sum of two corners could be off by an ulp of the larger.
  const Eigen::Vector3f centre =
      (0.5 * (box.min().cast<double>() + box.max().cast<double>())).cast<float>();
  for (Eigen::Vector3f& v : mesh->vertices) v -= centre;
}

}  // namespace aurora::mesh
