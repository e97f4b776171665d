#pragma once

#include <string>
#include <vector>

#include "common/mesh/triangle_mesh.h"
#include "eval/canvas.h"

namespace aurora::eval {

// Renders of the reconstructed mesh beside the ground truth for the episode report: the
// same viewpoints, the same scale and centre (the truth's bounding box) for both.
//
// Example (tools/run.cc, after the episode):
//
//   eval::WriteMeshComparisonPng(out + "/mesh.png", wire::FromLcm(r.mesh), r.truth.mesh);
//
// and in report.md: ![reconstructed (top) and ground truth (bottom)](mesh.png).
//
// Layout: a header strip of kMeshFigureHeaderPx above the columns names the views; a
// column of kMeshFigureLabelPx left of the rows names them ("reconstructed" on top, "ground
// truth" below, with triangle counts). Tile (row, view) covers columns
// [kMeshFigureLabelPx + view * size_px, + size_px) and rows
// [kMeshFigureHeaderPx + row * size_px, + size_px); its background is kMeshBackground.
// Views, in order: front (from -y), side (from +x), top (from +z), back (from +y), each
// turned 30 degrees about z and raised 20 degrees above the horizon (top: 70), so that
// three faces of a box show. Orthographic, one scale for all tiles: the truth's bounding box
// is centred in each tile and its widest projection over the views spans kMeshFill of one.
// Shading: flat, two-sided Lambert plus ambient, a light above-left of the viewer; 2x2
// supersampled. Deterministic and single-threaded: about 45 ms of CPU for 20k triangles in
// both rows at 3 x 320 px, and some 25 ms more to encode the PNG.
constexpr int kMeshFigureHeaderPx = 24;
constexpr int kMeshFigureLabelPx = 24;
constexpr double kMeshFill = 0.9;
constexpr Rgb kMeshBackground{255, 255, 255};
constexpr Rgb kMeshReconstructedTint{236, 150, 84};
constexpr Rgb kMeshTruthTint{150, 176, 214};

// `views` in 1..4, `size_px` in 32..2048. An empty (or wholly degenerate) reconstructed mesh
// leaves its row blank; with an empty truth, the reconstructed mesh's box sets the scale.
// @throws std::invalid_argument for views/size_px out of range or a triangle with a vertex
// index out of range (naming the mesh).
// `reconstructed_rgb`, when given, colours the reconstruction per vertex (one entry per
// vertex; each triangle drawn in its vertices' mean colour, shaded) instead of the tint.
// @throws std::invalid_argument also when it does not have one colour per vertex.
Canvas RenderMeshComparison(const mesh::TriangleMesh& reconstructed,
                            const mesh::TriangleMesh& truth, int views = 3, int size_px = 320,
                            const std::vector<Rgb>* reconstructed_rgb = nullptr);

// Writes RenderMeshComparison as an RGB PNG. @throws as RenderMeshComparison;
// image::ImageError (a std::runtime_error) naming `path` when it cannot be written.
void WriteMeshComparisonPng(const std::string& path, const mesh::TriangleMesh& reconstructed,
                            const mesh::TriangleMesh& truth, int views = 3, int size_px = 320,
                            const std::vector<Rgb>* reconstructed_rgb = nullptr);

}  // namespace aurora::eval
