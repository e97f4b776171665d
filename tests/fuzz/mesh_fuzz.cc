// libFuzzer target: the mesh loader users' files go through (OBJ, PLY, OFF, STL via Assimp,
// then our checks). The first byte picks the extension the file is written with.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "common/mesh/mesh_io.h"
#include "common/mesh/triangle_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > (1 << 16)) return 0;
  static const char* kExt[] = {".obj", ".ply", ".off", ".stl"};
  const std::string path = "/tmp/aurora_mesh_fuzz_" + std::to_string(getpid()) + kExt[data[0] % 4];
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return 0;
  std::fwrite(data + 1, 1, size - 1, f);
  std::fclose(f);
  try {
    aurora::mesh::LoadMesh(path);
  } catch (const aurora::mesh::MeshError&) {
    // the expected outcome for garbage
  }
  std::remove(path.c_str());
  return 0;
}
