#pragma once

#include "common/mesh/triangle_mesh.h"

namespace aurora::mesh {

// Closes the holes of a mesh whose edges are each used by at most two triangles: every loop
// of boundary edges gets a new vertex at its centroid and a fan of triangles oriented like
// the triangles around it. Boundaries where holes touch at a vertex are split into simple
// loops (each vertex once), so the fans add no edge of more than two triangles. Returns the
// number of loops closed.
int FillHoles(TriangleMesh* mesh);

}  // namespace aurora::mesh
