#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "common/geometry/angles.h"
#include "common/mesh/mesh_io.h"
#include "common/mesh/object_library.h"
#include "common/mesh/surface_sampling.h"
#include "common/mesh/triangle_mesh.h"
#include "services/camera/core/solid_texture.h"
#include "services/fusion/core/hole_filling.h"

namespace aurora::mesh {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// An axis-aligned box [0, size] with outward triangles: 8 vertices, 12 triangles, two per
// face, faces in the order -x, +x, -y, +y, -z, +z.
TriangleMesh Box(const Eigen::Vector3f& size) {
  TriangleMesh mesh;
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.emplace_back((i & 1) ? size.x() : 0.f, (i & 2) ? size.y() : 0.f,
                               (i & 4) ? size.z() : 0.f);
  }
  // Each face as a counter-clockwise quad seen from outside.
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    mesh.triangles.emplace_back(q[0], q[1], q[2]);
    mesh.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

// True when every directed edge is used once: neighbours agree on the orientation.
bool ConsistentlyOriented(const TriangleMesh& mesh) {
  std::set<std::pair<int, int>> directed;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (!directed.emplace(t[k], t[(k + 1) % 3]).second) return false;
    }
  }
  return true;
}

double TriangleArea(const TriangleMesh& mesh, const Eigen::Vector3i& t) {
  const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
  return 0.5 * (mesh.vertices[t[1]].cast<double>() - a)
                   .cross(mesh.vertices[t[2]].cast<double>() - a)
                   .norm();
}

// A fresh folder for the test's files, removed afterwards.
class MeshFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("aurora_mesh_test_" + std::to_string(::getpid()) + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& contents) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << contents;
    return path;
  }

  std::string ErrorOf(const std::string& path) {
    try {
      LoadMesh(path);
    } catch (const MeshError& e) {
      return e.what();
    }
    return "";
  }

  // A file `name` holding `contents` is refused with an error that names it and says `why`
  // (and `detail`, where given).
  void ExpectRefused(const std::string& name, const std::string& contents, const std::string& why,
                     const std::string& detail = "") {
    const std::string path = Write(name, contents);
    EXPECT_THAT(ErrorOf(path), AllOf(HasSubstr(path), HasSubstr(why), HasSubstr(detail))) << name;
  }

  std::filesystem::path dir_;
};

// A unit tetrahedron (0, x, y, z) as outward triangles; area 1.5 + sqrt(3)/2, volume 1/6.
using geometry::kPi;

const double kTetrahedronArea = 1.5 + std::sqrt(3.0) / 2;

// ---------------------------------------------------------------------------------------
// MeshStats

TEST(MeshStatsTest, UnitCubeAreaAndVolumeAreExact) {
  const MeshStats stats = ComputeStats(Box(Eigen::Vector3f::Ones()));
  EXPECT_EQ(stats.area_m2, 6.0);
  EXPECT_EQ(stats.volume_m3, 1.0);
  EXPECT_TRUE(stats.closed);
  EXPECT_EQ(stats.boundary_edges, 0);
  EXPECT_EQ(stats.nonmanifold_edges, 0);
  EXPECT_TRUE(stats.box.min() == Eigen::Vector3f::Zero());
  EXPECT_TRUE(stats.box.max() == Eigen::Vector3f::Ones());
}

TEST(MeshStatsTest, InwardFacingTrianglesGiveNegativeVolume) {
  TriangleMesh mesh = Box(Eigen::Vector3f::Ones());
  for (Eigen::Vector3i& t : mesh.triangles) std::swap(t[1], t[2]);
  EXPECT_EQ(ComputeStats(mesh).volume_m3, -1.0);
}

TEST(MeshStatsTest, RemovingAFaceOpensTheMesh) {
  TriangleMesh mesh = Box(Eigen::Vector3f::Ones());
  ASSERT_TRUE(IsClosed(mesh));
  mesh.triangles.pop_back();  // half of the +z face: a triangular hole
  EXPECT_FALSE(IsClosed(mesh));
  EXPECT_EQ(ComputeStats(mesh).boundary_edges, 3);
  mesh.triangles.pop_back();  // the whole +z face: a square hole
  const MeshStats stats = ComputeStats(mesh);
  EXPECT_FALSE(stats.closed);
  EXPECT_EQ(stats.boundary_edges, 4);
  EXPECT_EQ(stats.nonmanifold_edges, 0);
}

TEST(MeshStatsTest, ReportsNonManifoldEdges) {
  TriangleMesh mesh = Box(Eigen::Vector3f::Ones());
  mesh.triangles.push_back(mesh.triangles.front());  // a fin: its three edges used 3 times
  const MeshStats stats = ComputeStats(mesh);
  EXPECT_FALSE(stats.closed);
  EXPECT_EQ(stats.nonmanifold_edges, 3);
  EXPECT_FALSE(IsClosed(mesh));
}

TEST(MeshStatsTest, EmptyMeshIsNotClosed) { EXPECT_FALSE(IsClosed(TriangleMesh{})); }

// ---------------------------------------------------------------------------------------
// The object library

// Sizes as documented in object_library.cc: the largest bounding-box side of each object.
const std::map<std::string, double>& DocumentedLargestSide() {
  static const std::map<std::string, double> kSides = {{"cube", 0.05},     {"corner_block", 0.05},
                                                       {"l_block", 0.06},  {"pepper", 0.065},
                                                       {"cylinder", 0.06}, {"cross_block", 0.06}};
  return kSides;
}

TEST(ObjectLibraryTest, KnowsThePapersSixObjects) {
  EXPECT_THAT(KnownObjectNames(), ::testing::ElementsAre("cube", "corner_block", "l_block",
                                                         "pepper", "cylinder", "cross_block"));
}

class ObjectLibraryBuiltInTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ObjectLibraryBuiltInTest, IsAClosedOutwardManifoldCentredAtItsDocumentedSize) {
  const ObjectModel object = MakeObject(GetParam());
  EXPECT_EQ(object.name, GetParam());
  const MeshStats stats = ComputeStats(object.mesh);
  EXPECT_TRUE(stats.closed) << stats.boundary_edges << " boundary, " << stats.nonmanifold_edges
                            << " non-manifold edges";
  EXPECT_TRUE(ConsistentlyOriented(object.mesh));
  EXPECT_GT(stats.volume_m3, 0);
  // Solid, not a shell: the volume is a fair share of the bounding box's.
  EXPECT_GT(stats.volume_m3, 0.2 * stats.box.volume());
  EXPECT_LT(stats.box.center().norm(), 1e-6);
  EXPECT_NEAR(stats.box.sizes().maxCoeff(), DocumentedLargestSide().at(GetParam()), 1e-6);
  EXPECT_GT(stats.box.sizes().minCoeff(), 0.02);  // a few cm along every axis
  for (const Eigen::Vector3i& t : object.mesh.triangles) {
    ASSERT_TRUE((t.array() >= 0).all() &&
                (t.array() < static_cast<int>(object.mesh.vertices.size())).all());
    ASSERT_TRUE(t[0] != t[1] && t[1] != t[2] && t[2] != t[0]);
    ASSERT_GT(TriangleArea(object.mesh, t), 1e-10) << "degenerate triangle";
  }
  for (const Eigen::Vector3f& v : object.mesh.vertices) ASSERT_TRUE(v.allFinite());
}

TEST_P(ObjectLibraryBuiltInTest, ScalesToTheRequestedLargestSide) {
  const ObjectModel object = MakeObject(GetParam(), 0.08);
  const MeshStats stats = ComputeStats(object.mesh);
  EXPECT_NEAR(stats.box.sizes().maxCoeff(), 0.08, 1e-6);
  EXPECT_LT(stats.box.center().norm(), 1e-6);
  EXPECT_TRUE(stats.closed);
  EXPECT_GT(stats.volume_m3, 0);
  // The same object, only scaled: the texture seed does not depend on the size.
  EXPECT_EQ(object.texture_seed, MakeObject(GetParam()).texture_seed);
}

INSTANTIATE_TEST_SUITE_P(ObjectLibrary, ObjectLibraryBuiltInTest,
                         ::testing::ValuesIn(KnownObjectNames()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

TEST(ObjectLibraryTest, BuiltInVolumesAreThoseOfTheirShapes) {
  auto volume = [](const std::string& name) {
    return ComputeStats(MakeObject(name).mesh).volume_m3;
  };
  EXPECT_NEAR(volume("cube"), 0.05 * 0.05 * 0.05, 1e-9);
  EXPECT_NEAR(volume("l_block"), (0.06 * 0.02 + 0.02 * 0.02) * 0.03, 1e-9);
  EXPECT_NEAR(volume("cross_block"), 0.02 * 0.02 * 0.02 * 7, 1e-9);           // centre + six arms
  EXPECT_NEAR(volume("cylinder"), kPi * 0.02 * 0.02 * 0.06, 0.005 * 7.5e-5);  // 64-gon
  EXPECT_NEAR(volume("corner_block"), 0.05 * 0.05 * 0.05 - 0.03 * 0.03 * 0.03 / 6, 1e-9);
}

TEST(ObjectLibraryTest, EveryObjectHasItsOwnTextureSeed) {
  std::set<uint32_t> seeds;
  for (const std::string& name : KnownObjectNames()) seeds.insert(MakeObject(name).texture_seed);
  EXPECT_EQ(seeds.size(), KnownObjectNames().size());
}

TEST(ObjectLibraryTest, IsDeterministic) {
  const ObjectModel a = MakeObject("pepper"), b = MakeObject("pepper");
  ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
  for (size_t i = 0; i < a.mesh.vertices.size(); ++i) {
    ASSERT_EQ(a.mesh.vertices[i], b.mesh.vertices[i]);
  }
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
}

TEST(ObjectLibraryTest, UnknownNameListsTheKnownObjects) {
  try {
    MakeObject("teapot");
    FAIL() << "no MeshError";
  } catch (const MeshError& e) {
    const std::string message = e.what();
    EXPECT_THAT(message, HasSubstr("teapot"));
    for (const std::string& name : KnownObjectNames()) EXPECT_THAT(message, HasSubstr(name));
  }
}

TEST(ObjectLibraryTest, ScaleAndCentreHelpers) {
  TriangleMesh mesh = Box(Eigen::Vector3f(1, 2, 4));
  CenterOnBoundingBox(&mesh);
  ScaleToLargestSide(0.1, &mesh);
  const MeshStats stats = ComputeStats(mesh);
  EXPECT_LT(stats.box.center().norm(), 1e-7);
  EXPECT_TRUE(stats.box.sizes().isApprox(Eigen::Vector3f(0.025f, 0.05f, 0.1f)));
  EXPECT_THROW(ScaleToLargestSide(0, &mesh), MeshError);
  TriangleMesh empty;
  EXPECT_THROW(ScaleToLargestSide(0.1, &empty), MeshError);
}

class ObjectLibraryFileTest : public MeshFileTest {};

TEST_F(ObjectLibraryFileTest, LoadsAPathCentredAndScaledOnlyWhenAsked) {
  // A 2 × 4 × 8 box off the origin, in its own units.
  TriangleMesh box = Box(Eigen::Vector3f(2, 4, 8));
  for (Eigen::Vector3f& v : box.vertices) v += Eigen::Vector3f(10, 20, 30);
  const std::string path = (dir_ / "box.ply").string();
  SaveMeshPly(path, box);

  const ObjectModel own_units = MakeObject(path);
  EXPECT_EQ(own_units.name, path);
  MeshStats stats = ComputeStats(own_units.mesh);
  EXPECT_LT(stats.box.center().norm(), 1e-5);
  EXPECT_NEAR(stats.box.sizes().maxCoeff(), 8.0, 1e-5);
  EXPECT_TRUE(stats.closed);

  const ObjectModel scaled = MakeObject(path, 0.05);
  stats = ComputeStats(scaled.mesh);
  EXPECT_LT(stats.box.center().norm(), 1e-7);
  EXPECT_NEAR(stats.box.sizes().maxCoeff(), 0.05, 1e-7);
  EXPECT_EQ(scaled.texture_seed, own_units.texture_seed);
}

TEST_F(ObjectLibraryFileTest, TheTextureSeedIsTheFilesNotItsPaths) {
  // The same mesh by two paths (another checkout, a relative or absolute name) looks the same;
  // another mesh looks different.
  const TriangleMesh box = Box(Eigen::Vector3f(2, 4, 8));
  const std::string a = (dir_ / "a.ply").string();
  std::filesystem::create_directories(dir_ / "elsewhere");
  const std::string b = (dir_ / "elsewhere" / "b.ply").string();
  SaveMeshPly(a, box);
  SaveMeshPly(b, box);
  const std::string c = (dir_ / "c.ply").string();
  SaveMeshPly(c, Box(Eigen::Vector3f(2, 4, 9)));
  EXPECT_EQ(MakeObject(a).texture_seed, MakeObject(b).texture_seed);
  EXPECT_EQ(MakeObject(a).texture_seed,
            MakeObject((dir_ / "elsewhere" / ".." / "a.ply").string()).texture_seed);
  EXPECT_NE(MakeObject(a).texture_seed, MakeObject(c).texture_seed);
}

TEST_F(ObjectLibraryFileTest, ABadFileIsAMeshErrorNamingIt) {
  const std::string path = Write("garbage.dat", std::string("\x01\x02\x03 not a mesh"));
  try {
    MakeObject(path);
    FAIL() << "no MeshError";
  } catch (const MeshError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
}

// ---------------------------------------------------------------------------------------
// Mesh I/O

class MeshIoTest : public MeshFileTest {};

TEST_F(MeshIoTest, PlyRoundTripKeepsTheMesh) {
  for (const std::string& name : KnownObjectNames()) {
    SCOPED_TRACE(name);
    const TriangleMesh original = MakeObject(name).mesh;
    const std::string path = (dir_ / (name + ".ply")).string();
    SaveMeshPly(path, original);
    const TriangleMesh loaded = LoadMesh(path);
    ASSERT_EQ(loaded.vertices.size(), original.vertices.size());
    ASSERT_EQ(loaded.triangles.size(), original.triangles.size());
    const MeshStats a = ComputeStats(original), b = ComputeStats(loaded);
    EXPECT_NEAR(b.area_m2, a.area_m2, 1e-6 * a.area_m2);
    EXPECT_NEAR(b.volume_m3, a.volume_m3, 1e-6 * a.volume_m3);
    EXPECT_TRUE(b.closed);
    // The same positions, bit for bit (binary float32 both ways), in whatever order.
    auto sorted = [](const TriangleMesh& m) {
      std::vector<std::array<float, 3>> v;
      for (const Eigen::Vector3f& p : m.vertices) v.push_back({p.x(), p.y(), p.z()});
      std::sort(v.begin(), v.end());
      return v;
    };
    EXPECT_EQ(sorted(loaded), sorted(original));
  }
}

TEST_F(MeshIoTest, PlyIsBinaryLittleEndian) {
  const std::string path = (dir_ / "cube.ply").string();
  SaveMeshPly(path, Box(Eigen::Vector3f::Ones()));
  std::string contents(std::filesystem::file_size(path), '\0');
  std::ifstream(path, std::ios::binary)
      .read(contents.data(), static_cast<std::streamsize>(contents.size()));
  EXPECT_EQ(contents.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  const size_t header_end = contents.find("end_header\n");
  ASSERT_NE(header_end, std::string::npos);
  // 8 vertices × 3 floats, 12 faces × (1 count byte + 3 ints).
  EXPECT_EQ(contents.size() - header_end - 11, 8u * 12u + 12u * 13u);
}

// A tetrahedron whose vertex 0 has an x with 0x0A ('\n') as its first little-endian byte.
TriangleMesh TetrahedronStartingWithANewlineByte() {
  const uint32_t bits = 0x3E80000Au;  // just above 0.25
  float x0;
  std::memcpy(&x0, &bits, sizeof(x0));
  TriangleMesh mesh;
  mesh.vertices = {{x0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return mesh;
}

// Assimp 5.2 drops a '\n' that starts a binary PLY body: files like that are still written
// and read correctly (the cross_block's first vertex is one of them).
TEST_F(MeshIoTest, PlyWhoseBodyStartsWithANewlineByte) {
  const TriangleMesh original = TetrahedronStartingWithANewlineByte();
  const MeshStats expected = ComputeStats(original);

  const std::string saved = (dir_ / "saved.ply").string();
  SaveMeshPly(saved, original);
  MeshStats stats = ComputeStats(LoadMesh(saved));
  EXPECT_TRUE(stats.closed);
  EXPECT_NEAR(stats.volume_m3, expected.volume_m3, 1e-7);

  // Written by another tool: vertex 0 first, so the body's first byte is '\n'.
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nelement face 4\n"
      "property list uchar int vertex_indices\nend_header\n";
  for (const Eigen::Vector3f& v : original.vertices) {
    ply.append(reinterpret_cast<const char*>(v.data()), 3 * sizeof(float));
  }
  for (const Eigen::Vector3i& t : original.triangles) {
    ply.push_back(3);
    ply.append(reinterpret_cast<const char*>(t.data()), 3 * sizeof(int));
  }
  ASSERT_EQ(ply[ply.find("end_header\n") + 11], '\n');
  const TriangleMesh loaded = LoadMesh(Write("other.ply", ply));
  stats = ComputeStats(loaded);
  EXPECT_TRUE(stats.closed);
  EXPECT_EQ(loaded.vertices.size(), 4u);
  EXPECT_NEAR(stats.area_m2, expected.area_m2, 1e-6);
  EXPECT_NEAR(stats.volume_m3, expected.volume_m3, 1e-7);
  EXPECT_TRUE(std::any_of(loaded.vertices.begin(), loaded.vertices.end(),
                          [&](const Eigen::Vector3f& v) { return v == original.vertices[0]; }));
}

TEST_F(MeshIoTest, SaveToAnUnwritablePathThrows) {
  const std::string path = (dir_ / "no_such_folder" / "x.ply").string();
  try {
    SaveMeshPly(path, Box(Eigen::Vector3f::Ones()));
    FAIL() << "no MeshError";
  } catch (const MeshError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
}

TEST_F(MeshIoTest, LoadsAnObjCubeOfQuads) {
  const std::string path = Write("cube.obj",
                                 "# unit cube, quads\n"
                                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                                 "v 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
                                 "f 1 5 7 3\nf 2 4 8 6\nf 1 2 6 5\n"
                                 "f 3 7 8 4\nf 1 3 4 2\nf 5 6 8 7\n");
  const TriangleMesh mesh = LoadMesh(path);
  EXPECT_EQ(mesh.vertices.size(), 8u);
  EXPECT_EQ(mesh.triangles.size(), 12u);
  const MeshStats stats = ComputeStats(mesh);
  EXPECT_TRUE(stats.closed);
  EXPECT_NEAR(stats.area_m2, 6.0, 1e-9);
  EXPECT_NEAR(stats.volume_m3, 1.0, 1e-9);
}

TEST_F(MeshIoTest, LoadsAnOffTetrahedron) {
  const std::string path = Write("tet.off",
                                 "OFF\n4 4 6\n"
                                 "0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                                 "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  const MeshStats stats = ComputeStats(LoadMesh(path));
  EXPECT_TRUE(stats.closed);
  EXPECT_NEAR(stats.area_m2, kTetrahedronArea, 1e-6);
  EXPECT_NEAR(stats.volume_m3, 1.0 / 6, 1e-7);
}

TEST_F(MeshIoTest, LoadsAnStlTetrahedronWithItsCornersJoined) {
  // STL repeats every corner per facet; a closed surface must still come out closed.
  auto facet = [](const char* a, const char* b, const char* c) {
    return std::string("facet normal 0 0 0\nouter loop\nvertex ") + a + "\nvertex " + b +
           "\nvertex " + c + "\nendloop\nendfacet\n";
  };
  const std::string path =
      Write("tet.stl", "solid tet\n" + facet("0 0 0", "0 1 0", "1 0 0") +
                           facet("0 0 0", "1 0 0", "0 0 1") + facet("0 0 0", "0 0 1", "0 1 0") +
                           facet("1 0 0", "0 1 0", "0 0 1") + "endsolid tet\n");
  const TriangleMesh mesh = LoadMesh(path);
  EXPECT_EQ(mesh.vertices.size(), 4u);
  EXPECT_EQ(mesh.triangles.size(), 4u);
  const MeshStats stats = ComputeStats(mesh);
  EXPECT_TRUE(stats.closed);
  EXPECT_NEAR(stats.area_m2, kTetrahedronArea, 1e-6);
  EXPECT_NEAR(stats.volume_m3, 1.0 / 6, 1e-7);
}

// Assimp allocates what a header declares; a count the file cannot hold is refused before it
// reads (fuzz.mesh found a 40-byte OFF file that asked for 38 GB).
TEST_F(MeshIoTest, HeaderCountsTheFileCannotHoldAreRefused) {
  ExpectRefused("huge.off", "\n333333333333\n333333333333033333,033333,",
                "declares 333333333333 vertices");
  ExpectRefused("glued.off", "OFF3333313333333\n3", "3333313333333 vertices");
  ExpectRefused("huge2.off", "OFF\n4 900000000 0\n0 0 0\n", "900000000 faces");
  ExpectRefused("huge.ply",
                "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n"
                "property float x\nproperty float y\nproperty float z\n"
                "end_header\n0123456789ab",
                "declares 4000000000 elements");
  ExpectRefused("huge_ascii.ply",
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                "property float y\nproperty float z\nelement face 100000\n"
                "property list uchar int vertex_indices\nend_header\n"
                "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
                "declares 100000 elements");
  // The exact counts a small file holds still load (the tetrahedron of LoadsAnOffTetrahedron).
  const std::string tight = Write("tight.off",
                                  "OFF 4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                                  "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  EXPECT_TRUE(ComputeStats(LoadMesh(tight)).closed);
}

TEST_F(MeshIoTest, MissingFile) {
  const std::string path = (dir_ / "missing.obj").string();
  EXPECT_THAT(ErrorOf(path), AllOf(HasSubstr(path), HasSubstr("cannot open")));
}

TEST_F(MeshIoTest, GarbageFile) {
  std::string bytes;
  std::mt19937 rng(7);
  for (int i = 0; i < 2000; ++i) bytes.push_back(static_cast<char>(rng() & 0xFF));
  ExpectRefused("garbage.dat", bytes, "unknown format");
  ExpectRefused("garbage.ply", bytes, "format");
}

TEST_F(MeshIoTest, EmptyObj) {
  ExpectRefused("empty.obj", "", "no triangles");
  ExpectRefused("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n", "no triangles");
}

TEST_F(MeshIoTest, DegenerateObj) {
  ExpectRefused("line.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "degenerate");
  // Collinear along three axes: the bounding box has volume, the surface none.
  ExpectRefused("spikes.obj",
                "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 0 2 0\nv 0 0 1\n"
                "v 0 0 2\nf 1 2 3\nf 1 4 5\nf 1 6 7\n",
                "degenerate", "area is zero");
  ExpectRefused("flat.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n", "degenerate",
                "zero-length side");
}

TEST_F(MeshIoTest, NonFiniteCoordinates) {
  ExpectRefused("nan.obj",
                "v nan 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
                "non-finite");
}

// ---------------------------------------------------------------------------------------
// Surface sampling

TEST(SampleSurfaceTest, CountAndDeterminism) {
  const TriangleMesh mesh = MakeObject("pepper").mesh;
  std::vector<Eigen::Vector3f> normals;
  const auto a = SampleSurface(mesh, 5000, 42, &normals);
  EXPECT_EQ(a.size(), 5000u);
  EXPECT_EQ(normals.size(), 5000u);
  const auto b = SampleSurface(mesh, 5000, 42);
  EXPECT_EQ(a, b);
  const auto c = SampleSurface(mesh, 5000, 43);
  ASSERT_EQ(c.size(), a.size());
  int same = 0;
  for (size_t i = 0; i < a.size(); ++i) same += (a[i] == c[i]);
  EXPECT_EQ(same, 0);
  EXPECT_TRUE(SampleSurface(mesh, 0, 42).empty());
  EXPECT_THROW(SampleSurface(TriangleMesh{}, 10, 42), MeshError);
}

TEST(SampleSurfaceTest, CubeSamplesLieOnItsFacesWithOutwardUnitNormals) {
  const TriangleMesh mesh = MakeObject("cube").mesh;  // 5 cm, centred
  std::vector<Eigen::Vector3f> normals;
  const auto points = SampleSurface(mesh, 20000, 1, &normals);
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& p = points[i];
    int axis;
    const float extent = p.cwiseAbs().maxCoeff(&axis);
    ASSERT_NEAR(extent, 0.025f, 1e-5f) << p.transpose();
    ASSERT_NEAR(normals[i].norm(), 1.0f, 1e-5f);
    // The normal is that face's outward axis.
    const Eigen::Vector3f expected = Eigen::Vector3f::Unit(axis) * (p[axis] > 0 ? 1.0f : -1.0f);
    ASSERT_LT((normals[i] - expected).norm(), 1e-5f) << p.transpose();
  }
}

TEST(SampleSurfaceTest, NormalsPointOutwardOnConvexObjects) {
  for (const char* name : {"cylinder", "corner_block"}) {
    const TriangleMesh mesh = MakeObject(name).mesh;  // convex, centred on the origin
    std::vector<Eigen::Vector3f> normals;
    const auto points = SampleSurface(mesh, 5000, 3, &normals);
    for (size_t i = 0; i < points.size(); ++i) {
      ASSERT_NEAR(normals[i].norm(), 1.0f, 1e-5f);
      ASSERT_GT(normals[i].dot(points[i]), 0) << name;
    }
  }
}

TEST(SampleSurfaceTest, IsAreaWeighted) {
  // Faces of area 8, 4 and 2 (×2 each): -x/+x get 2/7 each, -y/+y 1/7, -z/+z 1/14.
  TriangleMesh mesh = Box(Eigen::Vector3f(1, 2, 4));
  for (Eigen::Vector3f& v : mesh.vertices) v -= Eigen::Vector3f(0.5f, 1, 2);
  constexpr int kCount = 200000;
  const auto points = SampleSurface(mesh, kCount, 9);
  const Eigen::Vector3f half(0.5f, 1, 2);
  std::array<int, 6> per_face{};     // -x, +x, -y, +y, -z, +z
  std::array<int, 4> per_quarter{};  // quarters of the +x face, in (y, z)
  for (const Eigen::Vector3f& p : points) {
    int axis;
    (p.cwiseQuotient(half)).cwiseAbs().maxCoeff(&axis);
    ++per_face[2 * axis + (p[axis] > 0)];
    if (axis == 0 && p.x() > 0) ++per_quarter[(p.y() > 0) + 2 * (p.z() > 0)];
  }
  const std::array<double, 6> expected = {2.0 / 7, 2.0 / 7, 1.0 / 7, 1.0 / 7, 1.0 / 14, 1.0 / 14};
  for (int f = 0; f < 6; ++f) {
    EXPECT_NEAR(static_cast<double>(per_face[f]) / kCount, expected[f], 0.01) << "face " << f;
  }
  // Uniform inside a face too, across its two triangles and within each.
  for (int q = 0; q < 4; ++q) {
    EXPECT_NEAR(static_cast<double>(per_quarter[q]) / per_face[1], 0.25, 0.01) << "quarter " << q;
  }
}

// ---------------------------------------------------------------------------------------
// Solid texture

float Luminance(const Eigen::Vector3f& rgb) {
  return 0.2126f * rgb.x() + 0.7152f * rgb.y() + 0.0722f * rgb.z();
}

// The luminance over a square patch `side_m` wide sampled every `step_m` on the plane
// through `origin` spanned by `u` and `v`.
std::vector<std::vector<float>> Patch(const SolidTexture& texture, const Eigen::Vector3f& origin,
                                      const Eigen::Vector3f& u, const Eigen::Vector3f& v,
                                      double side_m, double step_m) {
  const int n = static_cast<int>(std::lround(side_m / step_m)) + 1;
  std::vector<std::vector<float>> image(n, std::vector<float>(n));
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      image[r][c] = Luminance(texture.Albedo(origin + static_cast<float>(c * step_m) * u +
                                             static_cast<float>(r * step_m) * v));
    }
  }
  return image;
}

// Share of pixels whose luminance differs from the right or lower neighbour by > 0.1.
double StrongGradientShare(const std::vector<std::vector<float>>& image) {
  const size_t n = image.size();
  int strong = 0;
  for (size_t r = 0; r + 1 < n; ++r) {
    for (size_t c = 0; c + 1 < n; ++c) {
      strong += std::max(std::abs(image[r][c + 1] - image[r][c]),
                         std::abs(image[r + 1][c] - image[r][c])) > 0.1f;
    }
  }
  return static_cast<double>(strong) / static_cast<double>((n - 1) * (n - 1));
}

// Shi-Tomasi corners: local maxima of the structure tensor's smaller eigenvalue (3×3
// window of central differences) above `threshold`. Edges and stripes have none.
int CornerCount(const std::vector<std::vector<float>>& image, float threshold) {
  const int n = static_cast<int>(image.size());
  std::vector<std::vector<float>> gx(n, std::vector<float>(n, 0)), gy = gx, score = gx;
  for (int r = 1; r + 1 < n; ++r) {
    for (int c = 1; c + 1 < n; ++c) {
      gx[r][c] = 0.5f * (image[r][c + 1] - image[r][c - 1]);
      gy[r][c] = 0.5f * (image[r + 1][c] - image[r - 1][c]);
    }
  }
  for (int r = 2; r + 2 < n; ++r) {
    for (int c = 2; c + 2 < n; ++c) {
      float xx = 0, xy = 0, yy = 0;
      for (int dr = -1; dr <= 1; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
          xx += gx[r + dr][c + dc] * gx[r + dr][c + dc];
          xy += gx[r + dr][c + dc] * gy[r + dr][c + dc];
          yy += gy[r + dr][c + dc] * gy[r + dr][c + dc];
        }
      }
      score[r][c] = 0.5f * (xx + yy) - std::sqrt(0.25f * (xx - yy) * (xx - yy) + xy * xy);
    }
  }
  int corners = 0;
  for (int r = 2; r + 2 < n; ++r) {
    for (int c = 2; c + 2 < n; ++c) {
      if (score[r][c] < threshold) continue;
      bool is_max = true;
      for (int dr = -1; dr <= 1 && is_max; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
          if ((dr || dc) && score[r + dr][c + dc] > score[r][c]) is_max = false;
        }
      }
      corners += is_max;
    }
  }
  return corners;
}

TEST(SolidTextureTest, IsDeterministicAndDependsOnTheSeed) {
  const SolidTexture a(7), b(7), c(8);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> coordinate(-0.05f, 0.05f);
  int differ = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3f p(coordinate(rng), coordinate(rng), coordinate(rng));
    ASSERT_EQ(a.Albedo(p), a.Albedo(p));
    ASSERT_EQ(a.Albedo(p), b.Albedo(p));
    differ += (a.Albedo(p) - c.Albedo(p)).norm() > 0.05f;
  }
  EXPECT_GT(differ, 1500);
}

TEST(SolidTextureTest, AlbedoIsFiniteInTheUnitCube) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> coordinate(-0.2f, 0.2f);
  for (uint32_t seed : {0u, 1u, 0xFFFFFFFFu}) {
    const SolidTexture texture(seed);
    for (int i = 0; i < 100000; ++i) {
      const Eigen::Vector3f albedo =
          texture.Albedo(Eigen::Vector3f(coordinate(rng), coordinate(rng), coordinate(rng)));
      ASSERT_TRUE(albedo.allFinite());
      ASSERT_GE(albedo.minCoeff(), 0.0f);
      ASSERT_LE(albedo.maxCoeff(), 1.0f);
    }
  }
}

// What a feature tracker needs on a ~5 cm object at ~1 mm per pixel: on any 2 cm patch
// sampled every 0.5 mm, many strong edges (a flat or slowly varying texture has none), many
// corners (stripes have none), high contrast, colour, and no repeat at the feature size.
TEST(SolidTextureTest, IsRichInEdgesAndCornersAtTheMillimetreScale) {
  const SolidTexture texture(MakeObject("cube").texture_seed);
  const Eigen::Vector3f oblique_u = Eigen::Vector3f(1, 1, 0).normalized();
  const Eigen::Vector3f oblique_v = Eigen::Vector3f(-1, 1, 2).normalized();
  const std::vector<std::tuple<Eigen::Vector3f, Eigen::Vector3f, Eigen::Vector3f>> planes = {
      {Eigen::Vector3f(-0.01f, -0.01f, 0.025f), Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY()},
      {Eigen::Vector3f(0.025f, -0.02f, 0.0f), Eigen::Vector3f::UnitY(), Eigen::Vector3f::UnitZ()},
      {Eigen::Vector3f(-0.03f, 0.01f, -0.02f), Eigen::Vector3f::UnitZ(), Eigen::Vector3f::UnitX()},
      {Eigen::Vector3f(0.003f, -0.007f, 0.011f), oblique_u, oblique_v}};
  for (const auto& [origin, u, v] : planes) {
    SCOPED_TRACE(::testing::Message() << "patch at " << origin.transpose());
    const auto image = Patch(texture, origin, u, v, 0.02, 0.0005);
    EXPECT_GT(StrongGradientShare(image), 0.25);
    EXPECT_GE(CornerCount(image, 0.002f), 40);  // ~25 feature cells in 2 × 2 cm

    double sum = 0, sum2 = 0;
    for (const auto& row : image) {
      for (float l : row) {
        sum += l;
        sum2 += l * l;
      }
    }
    const double count = static_cast<double>(image.size() * image.size());
    const double stddev = std::sqrt(sum2 / count - (sum / count) * (sum / count));
    EXPECT_GT(stddev, 0.15);

    // Shifted by one feature size (4 mm) the pattern is a different one.
    const auto shifted = Patch(texture, origin + 0.004f * u, u, v, 0.02, 0.0005);
    double difference = 0;
    for (size_t r = 0; r < image.size(); ++r) {
      for (size_t c = 0; c < image.size(); ++c) difference += std::abs(image[r][c] - shifted[r][c]);
    }
    EXPECT_GT(difference / count, 0.1);
  }

  // Colourful: the channels differ, not a grey pattern.
  double chroma = 0;
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3f albedo =
        texture.Albedo(Eigen::Vector3f(0.0007f * i - 0.035f, 0.01f, 0.02f));
    chroma += albedo.maxCoeff() - albedo.minCoeff();
  }
  EXPECT_GT(chroma / 1000, 0.1);
}

TEST(SolidTextureTest, FeatureSizeScalesThePattern) {
  const SolidTexture fine(5, 0.004), coarse(5, 0.016);
  const auto fine_image = Patch(fine, Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitX(),
                                Eigen::Vector3f::UnitY(), 0.02, 0.0005);
  const auto coarse_image = Patch(coarse, Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitX(),
                                  Eigen::Vector3f::UnitY(), 0.02, 0.0005);
  EXPECT_GT(StrongGradientShare(fine_image), 2 * StrongGradientShare(coarse_image));
}

#ifdef NDEBUG
// Evaluated per rendered pixel: ~100 ns is the budget; this only catches gross regressions
// (an allocation or a loop per call), since test machines vary.
TEST(SolidTextureTest, IsFastInOptimisedBuilds) {
  const SolidTexture texture(3);
  constexpr int kCalls = 200000;
  float sink = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kCalls; ++i) {
    sink += texture.Albedo(Eigen::Vector3f(1e-4f * (i % 500), 1e-4f * (i / 500), 0.02f)).sum();
  }
  const double ns_per_call =
      std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count() /
      kCalls;
  RecordProperty("albedo_ns_per_call", std::to_string(ns_per_call));
  std::printf("SolidTexture::Albedo: %.1f ns per call (sink %g)\n", ns_per_call, sink);
  EXPECT_LT(ns_per_call, 1000.0);
}
#endif

}  // namespace
}  // namespace aurora::mesh

namespace aurora::mesh {
namespace {

TEST(MeshHoleFillingTest, ACubeWithFacesRemovedIsClosedAgainWithOutwardFaces) {
  TriangleMesh cube = MakeObject("cube").mesh;
  const double volume = ComputeStats(cube).volume_m3;
  // Remove a few triangles in two places.
  cube.triangles.erase(cube.triangles.begin() + 10, cube.triangles.begin() + 14);
  cube.triangles.erase(cube.triangles.begin() + 300, cube.triangles.begin() + 302);
  ASSERT_FALSE(IsClosed(cube));
  EXPECT_GE(FillHoles(&cube), 1);
  const MeshStats s = ComputeStats(cube);
  EXPECT_TRUE(s.closed);
  EXPECT_EQ(s.boundary_edges, 0);
  EXPECT_NEAR(s.volume_m3, volume, 0.01 * volume);  // outward: the volume stays positive
}

TEST(MeshHoleFillingTest, AClosedMeshIsLeftAlone) {
  TriangleMesh cube = MakeObject("cube").mesh;
  const size_t triangles = cube.triangles.size();
  EXPECT_EQ(FillHoles(&cube), 0);
  EXPECT_EQ(cube.triangles.size(), triangles);
}

}  // namespace
}  // namespace aurora::mesh
