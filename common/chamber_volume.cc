#include "chamber_volume.h"

#include "errors.h"

#include <algorithm>
#include <map>
#include <set>

namespace heart
{
  namespace
  {
    double det(const Point3 &a, const Point3 &b, const Point3 &c)
    {
      return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
             a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
  } // namespace

  std::vector<Triangle> oriented_faces(const TetMesh &mesh, unsigned int boundary_id)
  {
    // Opposite vertex of every cell face, keyed by the sorted face.
    std::map<Triangle, unsigned int> opposite;
    for (const auto &c : mesh.cells)
      for (int skip = 0; skip < 4; ++skip)
      {
        Triangle f;
        for (int i = 0, k = 0; i < 4; ++i)
          if (i != skip)
            f[k++] = c[i];
        std::sort(f.begin(), f.end());
        opposite[f] = c[skip];
      }
    std::vector<Triangle> out;
    for (std::size_t i = 0; i < mesh.faces.size(); ++i)
    {
      if (mesh.face_ids[i] != boundary_id)
        continue;
      Triangle f = mesh.faces[i], key = f;
      std::sort(key.begin(), key.end());
      const auto it = opposite.find(key);
      if (it == opposite.end())
        throw RunError("oriented_faces: a face tagged " + std::to_string(boundary_id) + " is no cell face");
      const Point3 &a = mesh.points[f[0]], &b = mesh.points[f[1]], &c = mesh.points[f[2]],
                   &o = mesh.points[it->second];
      const Point3 ab{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, ac{c[0] - a[0], c[1] - a[1], c[2] - a[2]},
        ao{o[0] - a[0], o[1] - a[1], o[2] - a[2]};
      if (det(ab, ac, ao) > 0) // the opposite vertex is on the normal's side: flip
        std::swap(f[1], f[2]);
      out.push_back(f);
    }
    return out;
  }

  double enclosed_volume(const std::vector<Point3> &points, const std::vector<Triangle> &triangles)
  {
    double six_volume = 0;
    // Directed edges; an edge whose reverse is absent lies on an open boundary loop.
    std::set<std::pair<unsigned int, unsigned int>> edges;
    for (const Triangle &t : triangles)
    {
      six_volume += det(points[t[0]], points[t[1]], points[t[2]]);
      for (int i = 0; i < 3; ++i)
        edges.emplace(t[i], t[(i + 1) % 3]);
    }
    std::map<unsigned int, unsigned int> next; // boundary edge a -> b, walked backwards to close
    for (const auto &[a, b] : edges)
      if (!edges.count({b, a}))
      {
        if (next.count(b))
          throw RunError("enclosed_volume: the surface's boundary is not a set of simple loops");
        next[b] = a;
      }
    while (!next.empty())
    {
      std::vector<unsigned int> loop{next.begin()->first};
      for (unsigned int v = next.at(loop[0]); v != loop[0]; v = next.at(v))
      {
        if (!next.count(v) || loop.size() > next.size())
          throw RunError("enclosed_volume: an open boundary of the surface does not close");
        loop.push_back(v);
      }
      Point3 c{0, 0, 0};
      for (unsigned int v : loop)
        for (int d = 0; d < 3; ++d)
          c[d] += points[v][d] / loop.size();
      for (std::size_t i = 0; i < loop.size(); ++i)
        six_volume += det(c, points[loop[i]], points[loop[(i + 1) % loop.size()]]);
      for (unsigned int v : loop)
        next.erase(v);
    }
    return six_volume / 6;
  }
} // namespace heart
