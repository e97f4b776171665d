#include "services/fusion/core/manifold_repair.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <tuple>
#include <utility>
#include <vector>

#include "common/geometry/angles.h"

namespace aurora::mesh {
namespace {

class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }

  int Find(int x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];  // path halving
      x = parent_[x];
    }
    return x;
  }

  // The smaller root becomes the root: the result does not depend on the order of the calls.
  void Union(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return;
    if (b < a) std::swap(a, b);
    parent_[b] = a;
  }

 private:
  std::vector<int> parent_;
};

// Half-edge h = 3 t + k runs from corner k of triangle t to corner k + 1.
int From(const TriangleMesh& m, int h) { return m.triangles[h / 3][h % 3]; }
int To(const TriangleMesh& m, int h) { return m.triangles[h / 3][(h % 3 + 1) % 3]; }
int Opposite(const TriangleMesh& m, int h) { return m.triangles[h / 3][(h % 3 + 2) % 3]; }

uint64_t EdgeKey(int a, int b) {
  const auto lo = static_cast<uint32_t>(std::min(a, b));
  const auto hi = static_cast<uint32_t>(std::max(a, b));
  return (static_cast<uint64_t>(lo) << 32) | hi;
}

// Pairs the half-edges of one edge lo-hi, `group[0..n)`, into twins. Returns false where
// they cannot be paired.
bool PairAroundEdge(const TriangleMesh& m, const std::vector<int>& group, std::vector<int>* twin) {
  if (group.size() % 2 != 0) return false;
  const int lo = std::min(From(m, group[0]), To(m, group[0]));
  const int hi = std::max(From(m, group[0]), To(m, group[0]));
  if (group.size() == 2) {
    if (From(m, group[0]) == From(m, group[1])) return false;  // the windings disagree
    (*twin)[group[0]] = group[1];
    (*twin)[group[1]] = group[0];
    return true;
  }
  // Angles of the opposite vertices around the axis d = lo -> hi (right-handed). A triangle
  // (lo, hi, c) has its outward normal d x u, u the direction of c off the axis: its outside
  // is towards larger angles, its inside towards smaller ones; a (hi, lo, c) the other way.
  const Eigen::Vector3d p_lo = m.vertices[lo].cast<double>();
  const Eigen::Vector3d d = (m.vertices[hi].cast<double>() - p_lo).normalized();
  Eigen::Vector3d e1 = Eigen::Vector3d::Zero();
  struct Sheet {
    double angle_rad;
    bool forward;  // lo -> hi
    int h;
  };
  std::vector<Sheet> around;
  for (int h : group) {
    const Eigen::Vector3d r = m.vertices[Opposite(m, h)].cast<double>() - p_lo;
    const Eigen::Vector3d u = r - d.dot(r) * d;
    if (e1.isZero()) {
      if (u.norm() == 0) return false;
      e1 = u.normalized();
    }
    double angle = std::atan2(u.dot(d.cross(e1)), u.dot(e1));
    // Coplanar triangles (sheets lying on each other) must compare equal: 1e-9 rad steps.
    angle = std::round(angle * 1e9) * 1e-9;
    if (angle <= -geometry::kPi) angle = geometry::kPi;
    around.push_back({angle, From(m, h) == lo, h});
  }
  // Sheets that do not cross alternate around the edge, lo -> hi and hi -> lo. Between two
  // triangles on one another, the lo -> hi one first (they face each other: two solids that
  // touch), else the other way; ties otherwise by half-edge: deterministic.
  auto alternates = [&] {
    for (size_t i = 0; i < around.size(); ++i) {
      if (around[i].forward == around[(i + 1) % around.size()].forward) return false;
    }
    return true;
  };
  for (const bool forward_first : {true, false}) {
    std::sort(around.begin(), around.end(), [&](const Sheet& x, const Sheet& y) {
      if (x.angle_rad != y.angle_rad) return x.angle_rad < y.angle_rad;
      if (x.forward != y.forward) return x.forward == forward_first;
      return x.h < y.h;
    });
    if (!alternates()) continue;
    // A lo -> hi triangle pairs with the hi -> lo one before it, on its inner side.
    const size_t n = around.size();
    for (size_t i = 0; i < n; ++i) {
      if (!around[i].forward) continue;
      const int h = around[i].h, g = around[(i + n - 1) % n].h;
      (*twin)[h] = g;
      (*twin)[g] = h;
    }
    return true;
  }
  return false;
}

}  // namespace

int RemoveBackToBackTriangles(TriangleMesh* mesh) {
  std::vector<bool> remove(mesh->triangles.size(), false);
  // Single triangles: the key is the sorted vertices, and the winding is even or odd
  // relative to that order (a cyclic rotation keeps it, one swap reverses it).
  {
    struct Entry {
      std::array<int, 3> key;
      bool odd;
      int t;
    };
    std::vector<Entry> entries;
    entries.reserve(mesh->triangles.size());
    for (size_t t = 0; t < mesh->triangles.size(); ++t) {
      const Eigen::Vector3i& f = mesh->triangles[t];
      std::array<int, 3> key{f[0], f[1], f[2]};
      bool odd = false;
      for (const int k : {0, 1, 0}) {
        if (key[k] > key[k + 1]) {
          std::swap(key[k], key[k + 1]);
          odd = !odd;
        }
      }
      entries.push_back({key, odd, static_cast<int>(t)});
    }
    std::sort(entries.begin(), entries.end(), [](const Entry& x, const Entry& y) {
      return std::tie(x.key, x.odd, x.t) < std::tie(y.key, y.odd, y.t);
    });
    for (size_t i = 0; i < entries.size();) {
      size_t j = i;
      while (j < entries.size() && entries[j].key == entries[i].key) ++j;
      // entries[i, j): the even ones first, then the odd ones; pair them off.
      size_t odd = i;
      while (odd < j && !entries[odd].odd) ++odd;
      for (size_t e = i, o = odd; e < odd && o < j; ++e, ++o) {
        remove[entries[e].t] = remove[entries[o].t] = true;
      }
      i = j;
    }
  }
  // Quads: two triangles across an edge x-y, (x, y, p) and (y, x, q), bound the directed
  // cycle y p x q; the other side of a wall may cut the same quad along p-q, so the cycle is
  // the key (from its lowest vertex) and the other side has the reversed cycle.
  {
    struct Quad {
      std::array<int, 4> cycle;
      int t1, t2;
    };
    std::vector<Quad> quads;
    std::vector<std::pair<uint64_t, int>> by_edge;
    for (size_t t = 0; t < mesh->triangles.size(); ++t) {
      if (remove[t]) continue;
      for (int k = 0; k < 3; ++k) {
        const int h = 3 * static_cast<int>(t) + k;
        by_edge.emplace_back(EdgeKey(From(*mesh, h), To(*mesh, h)), h);
      }
    }
    std::sort(by_edge.begin(), by_edge.end());
    for (size_t i = 0; i + 1 < by_edge.size(); ++i) {
      if (by_edge[i].first != by_edge[i + 1].first) continue;
      if (i + 2 < by_edge.size() && by_edge[i + 2].first == by_edge[i].first) continue;
      if (i > 0 && by_edge[i - 1].first == by_edge[i].first) continue;
      const int h = by_edge[i].second, g = by_edge[i + 1].second;
      if (From(*mesh, h) != To(*mesh, g)) continue;  // windings disagree
      std::array<int, 4> c{To(*mesh, h), Opposite(*mesh, h), From(*mesh, h), Opposite(*mesh, g)};
      if (c[1] == c[3]) continue;
      std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
      quads.push_back({c, h / 3, g / 3});
    }
    std::sort(quads.begin(), quads.end(), [](const Quad& x, const Quad& y) {
      return std::tie(x.cycle, x.t1, x.t2) < std::tie(y.cycle, y.t1, y.t2);
    });
    for (const Quad& q : quads) {
      // The reversed cycle from the same lowest vertex: c0 c3 c2 c1.
      const std::array<int, 4> r{q.cycle[0], q.cycle[3], q.cycle[2], q.cycle[1]};
      auto it = std::lower_bound(
          quads.begin(), quads.end(), r,
          [](const Quad& x, const std::array<int, 4>& key) { return x.cycle < key; });
      for (; it != quads.end() && it->cycle == r; ++it) {
        const int ts[4] = {q.t1, q.t2, it->t1, it->t2};
        if (std::any_of(std::begin(ts), std::end(ts), [&](int t) { return remove[t]; })) continue;
        for (int t : ts) remove[t] = true;
        break;
      }
    }
  }
  std::vector<Eigen::Vector3i> kept;
  kept.reserve(mesh->triangles.size());
  for (size_t t = 0; t < mesh->triangles.size(); ++t) {
    if (!remove[t]) kept.push_back(mesh->triangles[t]);
  }
  const int removed = static_cast<int>(mesh->triangles.size() - kept.size());
  mesh->triangles = std::move(kept);
  return removed;
}

ManifoldRepairStats SplitNonManifold(TriangleMesh* mesh) {
  ManifoldRepairStats stats;
  const TriangleMesh& m = *mesh;
  const int num_half_edges = 3 * static_cast<int>(m.triangles.size());

  // 1. Twins: the half-edges grouped by edge, then paired.
  std::vector<std::pair<uint64_t, int>> by_edge(num_half_edges);
  for (int h = 0; h < num_half_edges; ++h) by_edge[h] = {EdgeKey(From(m, h), To(m, h)), h};
  std::sort(by_edge.begin(), by_edge.end());
  std::vector<int> twin(num_half_edges, -1);
  std::vector<int> group;
  for (size_t i = 0; i < by_edge.size();) {
    size_t j = i;
    group.clear();
    while (j < by_edge.size() && by_edge[j].first == by_edge[i].first)
      group.push_back(by_edge[j++].second);
    i = j;
    if (group.size() == 1) continue;  // a boundary edge
    if (!PairAroundEdge(m, group, &twin)) {
      for (int h : group) twin[h] = -1;  // open, not half-joined
      ++stats.edges_unpaired;
      continue;
    }
    if (group.size() > 2) ++stats.edges_split;
  }

  // 2. Fans: corner 3 t + k (vertex k of triangle t) joins the corner at the same vertex
  // of the twin's triangle across each of its two edges.
  DisjointSets fans(num_half_edges);
  for (int h = 0; h < num_half_edges; ++h) {
    const int g = twin[h];
    if (g < h) continue;  // each pair once (and none for -1)
    const int t = h / 3, k = h % 3, s = g / 3, l = g % 3;
    // h: corner k (from) -> k + 1 (to); g runs the other way: corner l + 1 is h's `from`.
    fans.Union(3 * t + k, 3 * s + (l + 1) % 3);
    fans.Union(3 * t + (k + 1) % 3, 3 * s + l);
  }
  // The first fan of a vertex (lowest corner) keeps the vertex; others get copies.
  std::vector<int> fan_vertex(num_half_edges, -1);  // by fan root
  std::vector<int> first_root(m.vertices.size(), -1);
  std::vector<Eigen::Vector3i> triangles = m.triangles;
  for (int c = 0; c < num_half_edges; ++c) {
    const int v = m.triangles[c / 3][c % 3];
    const int root = fans.Find(c);
    if (fan_vertex[root] < 0) {
      if (first_root[v] < 0) {
        first_root[v] = root;
        fan_vertex[root] = v;
      } else {
        fan_vertex[root] = static_cast<int>(mesh->vertices.size());
        mesh->vertices.push_back(mesh->vertices[v]);
        ++stats.vertices_added;
      }
    }
    triangles[c / 3][c % 3] = fan_vertex[root];
  }
  mesh->triangles = std::move(triangles);
  return stats;
}

int RemoveNonManifoldEdgeTriangles(TriangleMesh* mesh) {
  const TriangleMesh& m = *mesh;
  std::vector<std::pair<uint64_t, int>> by_edge;
  by_edge.reserve(3 * m.triangles.size());
  for (int h = 0; h < 3 * static_cast<int>(m.triangles.size()); ++h) {
    by_edge.emplace_back(EdgeKey(From(m, h), To(m, h)), h);
  }
  std::sort(by_edge.begin(), by_edge.end());
  std::vector<bool> remove(m.triangles.size(), false);
  for (size_t i = 0; i < by_edge.size();) {
    size_t j = i;
    while (j < by_edge.size() && by_edge[j].first == by_edge[i].first) ++j;
    if (j - i > 2) {
      for (size_t k = i; k < j; ++k) remove[by_edge[k].second / 3] = true;
    }
    i = j;
  }
  std::vector<Eigen::Vector3i> kept;
  kept.reserve(m.triangles.size());
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    if (!remove[t]) kept.push_back(m.triangles[t]);
  }
  const int removed = static_cast<int>(m.triangles.size() - kept.size());
  mesh->triangles = std::move(kept);
  return removed;
}

int KeepLargestComponent(TriangleMesh* mesh) {
  if (mesh->triangles.empty()) return 0;
  const size_t num_vertices = mesh->vertices.size();
  DisjointSets sets(num_vertices);
  for (const Eigen::Vector3i& t : mesh->triangles) {
    sets.Union(t[0], t[1]);
    sets.Union(t[0], t[2]);
  }
  std::vector<int> size(num_vertices, 0);
  for (const Eigen::Vector3i& t : mesh->triangles) ++size[sets.Find(t[0])];
  // Roots are their component's lowest vertex: the first maximum is the tie-break.
  const int best = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
  std::vector<Eigen::Vector3i> triangles;
  std::vector<int> new_index(num_vertices, -1);
  for (const Eigen::Vector3i& t : mesh->triangles) {
    if (sets.Find(t[0]) != best) continue;
    triangles.push_back(t);
    for (int k = 0; k < 3; ++k) new_index[t[k]] = 0;
  }
  // Vertices keep their order.
  std::vector<Eigen::Vector3f> vertices;
  for (size_t v = 0; v < num_vertices; ++v) {
    if (new_index[v] < 0) continue;
    new_index[v] = static_cast<int>(vertices.size());
    vertices.push_back(mesh->vertices[v]);
  }
  for (Eigen::Vector3i& t : triangles) {
    for (int k = 0; k < 3; ++k) t[k] = new_index[t[k]];
  }
  const int removed = static_cast<int>(mesh->triangles.size() - triangles.size());
  mesh->vertices = std::move(vertices);
  mesh->triangles = std::move(triangles);
  return removed;
}

}  // namespace aurora::mesh
