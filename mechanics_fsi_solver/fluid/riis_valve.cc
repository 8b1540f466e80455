#include "riis_valve.h"

#include "errors.h"

#include <algorithm>
#include <cmath>

namespace heart::mechanics
{
  namespace
  {
    using Barycentric = std::array<double, 4>;

    /// The degree-2, 4-point rule on each of the 8^level pieces of the midpoint subdivision of a
    /// tetrahedron, as barycentric coordinates of the parent (equal weights).
    std::vector<Barycentric> subdivided_rule(unsigned int level)
    {
      std::vector<std::array<Barycentric, 4>> pieces{{{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}}};
      for (unsigned int l = 0; l < level; ++l)
      {
        std::vector<std::array<Barycentric, 4>> finer;
        for (const auto &c : pieces)
        {
          auto mid = [&](unsigned int i, unsigned int j) {
            Barycentric m;
            for (unsigned int k = 0; k < 4; ++k)
              m[k] = 0.5 * (c[i][k] + c[j][k]);
            return m;
          };
          const Barycentric m01 = mid(0, 1), m02 = mid(0, 2), m03 = mid(0, 3), m12 = mid(1, 2), m13 = mid(1, 3),
                            m23 = mid(2, 3);
          // Four corners, and the octahedron split about its diagonal m02-m13.
          finer.push_back({c[0], m01, m02, m03});
          finer.push_back({m01, c[1], m12, m13});
          finer.push_back({m02, m12, c[2], m23});
          finer.push_back({m03, m13, m23, c[3]});
          finer.push_back({m02, m13, m01, m12});
          finer.push_back({m02, m13, m12, m23});
          finer.push_back({m02, m13, m23, m03});
          finer.push_back({m02, m13, m03, m01});
        }
        pieces.swap(finer);
      }
      const double             a = 0.5854101966249685, b = 0.1381966011250105;
      std::vector<Barycentric> points;
      for (const auto &c : pieces)
        for (unsigned int q = 0; q < 4; ++q)
        {
          Barycentric x{};
          for (unsigned int v = 0; v < 4; ++v)
            for (unsigned int k = 0; k < 4; ++k)
              x[k] += (v == q ? a : b) * c[v][k];
          points.push_back(x);
        }
      return points;
    }

    const std::vector<Barycentric> &rule(unsigned int level)
    {
      static const std::array<std::vector<Barycentric>, 4> rules{subdivided_rule(0), subdivided_rule(1),
                                                                  subdivided_rule(2), subdivided_rule(3)};
      return rules[level];
    }

    double cell_volume(const RiisValve::Vertices &x)
    {
      double e[3][3];
      for (unsigned int i = 0; i < 3; ++i)
        for (unsigned int c = 0; c < 3; ++c)
          e[i][c] = x[i + 1][c] - x[0][c];
      return std::abs(e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) - e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                      e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0])) /
             6;
    }
  } // namespace

  RiisValve::RiisValve(const CaseValve &v, const Parameters &parameters)
    : valve(v)
    , p(parameters)
    , current(v.closed.vertices)
    , distance(v.closed)
  {
    bound();
  }

  void RiisValve::bound()
  {
    lower = upper = current.front();
    for (const Point3 &x : current)
      for (unsigned int k = 0; k < 3; ++k)
        lower[k] = std::min(lower[k], x[k]), upper[k] = std::max(upper[k], x[k]);
    for (unsigned int k = 0; k < 3; ++k)
      lower[k] -= p.half_thickness, upper[k] += p.half_thickness;
  }

  double RiisValve::delta(double y, double epsilon)
  {
    return std::abs(y) < epsilon ? (1 + std::cos(M_PI * y / epsilon)) / (2 * epsilon) : 0.0;
  }

  namespace
  {
    Point3 placed(const CaseValve &v, std::size_t i, double c, const std::vector<Point3> &mesh_displacement)
    {
      Point3 x;
      for (unsigned int k = 0; k < 3; ++k)
        x[k] = v.closed.vertices[i][k] + c * v.opening[i][k] + (mesh_displacement.empty() ? 0.0 : mesh_displacement[i][k]);
      return x;
    }
  } // namespace

  void RiisValve::move(double c, const std::vector<Point3> &mesh_displacement)
  {
    for (std::size_t i = 0; i < current.size(); ++i)
      current[i] = placed(valve, i, c, mesh_displacement);
    distance.move_vertices(current);
    bound();
  }

  void RiisValve::place(const std::vector<Point3> &vertices)
  {
    if (vertices.size() != current.size())
      throw RunError("valve " + name() + ": " + std::to_string(vertices.size()) + " vertices to place, the surface has " +
                     std::to_string(current.size()));
    current = vertices;
    distance.move_vertices(current);
    bound();
  }

  double RiisValve::distance_to(double c, const std::vector<Point3> &mesh_displacement) const
  {
    double largest = 0;
    for (std::size_t i = 0; i < current.size(); ++i)
    {
      const Point3 x = placed(valve, i, c, mesh_displacement);
      largest        = std::max(largest, std::hypot(x[0] - current[i][0], x[1] - current[i][1], x[2] - current[i][2]));
    }
    return largest;
  }

  bool RiisValve::add_cell_matrix(const Vertices &x, std::array<double, 16> &M, double opening_rate,
                                  std::array<double, 12> *F) const
  {
    // Most cells are far from the valve: their box misses the valve's.
    for (unsigned int k = 0; k < 3; ++k)
      if (std::max({x[0][k], x[1][k], x[2][k], x[3][k]}) < lower[k] || std::min({x[0][k], x[1][k], x[2][k], x[3][k]}) > upper[k])
        return false;
    double diameter = 0;
    Point3 centre{};
    for (unsigned int a = 0; a < 4; ++a)
    {
      for (unsigned int k = 0; k < 3; ++k)
        centre[k] += 0.25 * x[a][k];
      for (unsigned int b = a + 1; b < 4; ++b)
        diameter = std::max(diameter, std::hypot(x[a][0] - x[b][0], x[a][1] - x[b][1], x[a][2] - x[b][2]));
    }
    const double eps = p.half_thickness;
    // Every point of the cell is within its diameter of the centre.
    std::vector<double> phi;
    distance.evaluate({centre}, phi, eps + diameter);
    if (!(std::abs(phi[0]) < eps + diameter))
      return false;
    const unsigned int level  = unsigned(std::clamp(std::ceil(std::log2(diameter / (2 * eps))), 0.0, 3.0));
    const auto        &points = rule(level);
    std::vector<Point3> at(points.size());
    for (std::size_t q = 0; q < points.size(); ++q)
      for (unsigned int k = 0; k < 3; ++k)
        at[q][k] = points[q][0] * x[0][k] + points[q][1] * x[1][k] + points[q][2] * x[2][k] + points[q][3] * x[3][k];
    distance.evaluate(at, phi, eps);
    const double weight  = cell_volume(x) / double(points.size()) * p.resistance / eps;
    const bool   moving  = F && opening_rate != 0;
    std::vector<SignedDistance::ClosestPoint> closest;
    if (moving)
      distance.closest_points(at, closest, eps);
    bool touched = false;
    for (std::size_t q = 0; q < points.size(); ++q)
    {
      const double s = weight * delta(phi[q], eps);
      if (s == 0)
        continue;
      touched = true;
      for (unsigned int a = 0; a < 4; ++a)
        for (unsigned int b = 0; b < 4; ++b)
          M[4 * a + b] += s * points[q][a] * points[q][b];
      if (!moving || closest[q].triangle < 0)
        continue;
      // u_Γ = ċ d_k, interpolated on the closest triangle.
      const auto &t = valve.closed.triangles[unsigned(closest[q].triangle)];
      for (unsigned int i = 0; i < 3; ++i)
      {
        double velocity = 0;
        for (unsigned int j = 0; j < 3; ++j)
          velocity += closest[q].weights[j] * valve.opening[t[j]][i];
        for (unsigned int a = 0; a < 4; ++a)
          (*F)[3 * a + i] += s * points[q][a] * opening_rate * velocity;
      }
    }
    return touched;
  }

  TriangleSurface RiisValve::surface() const
  {
    TriangleSurface s = valve.closed;
    s.vertices        = current;
    return s;
  }
} // namespace heart::mechanics
