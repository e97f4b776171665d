#include "common/mesh/hole_filling.h"

#include <map>
#include <set>
#include <utility>
#include <vector>

namespace aurora::mesh {

int FillHoles(TriangleMesh* mesh) {
  // Directed half-edges a->b of every triangle; a boundary half-edge has no twin b->a.
  std::set<std::pair<int, int>> half_edges;
  for (const Eigen::Vector3i& t : mesh->triangles) {
    for (int k = 0; k < 3; ++k) half_edges.insert({t[k], t[(k + 1) % 3]});
  }
  // A hole's loop runs against its triangles' direction: boundary half-edge a->b gives the
  // loop edge b->a. Where a vertex has several loop edges leaving it (two holes touching at
  // a vertex), the edges are taken one at a time, so any boundary splits into simple loops.
  std::map<int, std::vector<int>> next;
  for (const auto& [a, b] : half_edges) {
    if (!half_edges.count({b, a})) next[b].push_back(a);
  }
  int closed = 0;
  for (auto& [start, outs] : next) {
    while (!outs.empty()) {
      std::vector<int> loop{start};
      int v = start;
      bool ok = true;
      while (true) {
        auto it = next.find(v);
        if (it == next.end() || it->second.empty()) {
          ok = false;  // a dead end: not a loop
          break;
        }
        const int w = it->second.back();
        it->second.pop_back();
        if (w == start) break;
        if (loop.size() > mesh->vertices.size()) {
          ok = false;
          break;
        }
        loop.push_back(w);
        v = w;
      }
      if (!ok || loop.size() < 3) continue;
      Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
      for (int i : loop) centroid += mesh->vertices[i];
      centroid /= static_cast<float>(loop.size());
      const int c = static_cast<int>(mesh->vertices.size());
      mesh->vertices.push_back(centroid);
      for (size_t i = 0; i < loop.size(); ++i) {
        // The loop edge loop[i] -> loop[i+1] is the reverse of its neighbour's edge, so the
        // new triangle (loop[i], loop[i+1], c) faces the same way as the neighbour.
        mesh->triangles.emplace_back(loop[i], loop[(i + 1) % loop.size()], c);
      }
      ++closed;
    }
  }
  return closed;
}

}  // namespace aurora::mesh
