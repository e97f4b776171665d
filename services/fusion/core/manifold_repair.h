#pragma once

#include "common/mesh/triangle_mesh.h"

namespace aurora::mesh {

struct ManifoldRepairStats {
  int edges_split = 0;     // edges of 4, 6, ... triangles cut into pairs
  int edges_unpaired = 0;  // edges whose triangles could not be paired (left open)
  int vertices_added = 0;  // copies made where several fans met at one vertex
};

// Removes the pairs of triangles on the same three vertices with opposite windings: a wall
// of no thickness, the two sides of which are both surface (an iso-surface can lie on itself
// where the implicit function is at the iso-value on a grid face). Without the wall the
// surfaces on either side join. Leaves the vertices as they are; returns the number of
// triangles removed.
int RemoveBackToBackTriangles(TriangleMesh* mesh);

// Makes a consistently oriented mesh manifold without removing a triangle, where a surface
// touches itself — as a marching-cubes iso-surface does where two of its sheets meet along an
// edge (the edge has 4, 6, ... triangles) or at a vertex (a bowtie):
//  1. At an edge of 2k triangles, k using it as a->b and k as b->a, each a->b triangle is
//     paired with its neighbour around the edge on its inner side (behind its normal), which
//     is a b->a triangle: the pairs are the sheets' own edges, each enclosing its own solid.
//  2. Every vertex whose triangles, joined across their paired edges, form several fans gets
//     a copy per fan after the first: the sheets no longer share the edge or the vertex.
// Edges that cannot be paired (odd counts, neighbours that disagree on the winding) are left
// to their triangles unpaired, as boundary edges. The first fan of a vertex keeps its index;
// new vertices are appended, so the result is deterministic.
ManifoldRepairStats SplitNonManifold(TriangleMesh* mesh);

// The last resort where SplitNonManifold could not pair an edge's triangles or their fans
// still meet (a sheet whose fan passes the edge twice): removes every triangle on an edge of
// more than two, leaving a hole (see FillHoles). Returns the number of triangles removed.
int RemoveNonManifoldEdgeTriangles(TriangleMesh* mesh);

// Keeps the connected component (triangles joined through shared vertices) with the most
// triangles (on a tie, the one with the lowest vertex index) and drops the vertices no longer
// used; the kept vertices keep their order. Returns the number of triangles removed.
int KeepLargestComponent(TriangleMesh* mesh);

}  // namespace aurora::mesh
