#pragma once

#include <string>

#include "common/mesh/triangle_mesh.h"

namespace aurora::mesh {

// Reads OBJ, PLY, OFF or STL (by content, through Assimp), triangulated, identical vertices
// joined. @throws MeshError naming the file for a missing/unreadable file, an unknown
// format, a mesh with no triangles, or a degenerate one (zero area or a flat/zero extent,
// non-finite coordinates).
TriangleMesh LoadMesh(const std::string& path);

// Writes binary little-endian PLY. @throws MeshError when the file cannot be written.
void SaveMeshPly(const std::string& path, const TriangleMesh& mesh);

}  // namespace aurora::mesh
