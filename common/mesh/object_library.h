#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/mesh/triangle_mesh.h"

namespace aurora::mesh {

// An object to reconstruct: its closed mesh in the object frame O (origin at the centre of
// its bounding box) and the seed of its procedural texture.
struct ObjectModel {
  std::string name;  // "cube", ... or the file path
  TriangleMesh mesh;
  uint32_t texture_seed = 0;  // a user mesh: of its file's content (not its path)
};

// The paper's six objects: cube, corner_block, l_block, pepper, cylinder, cross_block.
std::vector<std::string> KnownObjectNames();

// A built-in object by name, or any mesh file (OBJ, PLY, OFF, STL) by path. The mesh is
// centred on its bounding-box centre and, when `largest_side_m` > 0, scaled so that the
// largest side of its bounding box is that long (built-ins have realistic default sizes of
// a few cm). @throws MeshError — for an unknown name, the message lists the known ones.
ObjectModel MakeObject(const std::string& name_or_path, double largest_side_m = 0);

// Scales `mesh` about the origin so that the largest bounding-box side is `largest_side_m`.
void ScaleToLargestSide(double largest_side_m, TriangleMesh* mesh);

// Translates `mesh` so that its bounding-box centre is the origin.
void CenterOnBoundingBox(TriangleMesh* mesh);

}  // namespace aurora::mesh
