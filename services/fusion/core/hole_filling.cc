#include "services/fusion/core/hole_filling.h"

#include <cstddef>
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
  // a vertex), the edges are taken one at a time.
  std::map<int, std::vector<int>> next;
  for (const auto& [a, b] : half_edges) {
    if (!half_edges.count({b, a})) next[b].push_back(a);
  }
  int closed = 0;
  auto close_loop = [&](std::vector<int>::const_iterator first,
                        std::vector<int>::const_iterator last) {
    const size_t n = static_cast<size_t>(last - first);
    if (n < 3) return;
    Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
    for (auto it = first; it != last; ++it) centroid += mesh->vertices[*it];
    centroid /= static_cast<float>(n);
    const int c = static_cast<int>(mesh->vertices.size());
    mesh->vertices.push_back(centroid);
    for (size_t i = 0; i < n; ++i) {
      // The loop edge a -> b is the reverse of its neighbour's edge, so the new triangle
      // (a, b, c) faces the same way as the neighbour.
      mesh->triangles.emplace_back(first[i], first[(i + 1) % n], c);
    }
    ++closed;
  };
  std::map<int, size_t> position;  // of each vertex on the path being followed
  for (auto& [start, outs] : next) {
    while (!outs.empty()) {
      // Follow the loop edges from `start`. Coming back to a vertex already on the path
      // (the start, or a vertex where two holes touch) closes the simple loop from there:
      // a fan over a loop that passed a vertex twice would give that vertex's spoke four
      // triangles.
      std::vector<int> path{start};
      position.clear();
      position[start] = 0;
      int v = start;
      while (!path.empty()) {
        auto it = next.find(v);
        if (it == next.end() || it->second.empty()) break;  // a dead end: not a loop
        const int w = it->second.back();
        it->second.pop_back();
        auto seen = position.find(w);
        if (seen == position.end()) {
          position[w] = path.size();
          path.push_back(w);
          v = w;
          continue;
        }
        const size_t j = seen->second;
        close_loop(path.cbegin() + static_cast<std::ptrdiff_t>(j), path.cend());
        for (size_t k = j + 1; k < path.size(); ++k) position.erase(path[k]);
        path.resize(j + 1);
        if (j == 0) break;  // back at the start
        v = w;
      }
    }
  }
  return closed;
}

}  // namespace aurora::mesh
