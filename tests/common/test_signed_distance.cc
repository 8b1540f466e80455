#include "signed_distance.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>

namespace
{
  using heart::SignedDistance;
  using heart::TriangleSurface;
  using Point = SignedDistance::Point;

  const double pi = std::acos(-1.0);

  Point operator-(const Point &a, const Point &b)
  {
    return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  }

  Point operator+(const Point &a, const Point &b)
  {
    return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
  }

  Point operator*(const double s, const Point &a)
  {
    return {s * a[0], s * a[1], s * a[2]};
  }

  double dot(const Point &a, const Point &b)
  {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  }

  Point cross(const Point &a, const Point &b)
  {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  }

  double norm(const Point &a)
  {
    return std::sqrt(dot(a, a));
  }

  Point face_normal(const TriangleSurface &s, const std::array<unsigned int, 3> &t)
  {
    return cross(s.vertices[t[1]] - s.vertices[t[0]], s.vertices[t[2]] - s.vertices[t[0]]);
  }

  /// Subdivided icosahedron on the sphere of radius `radius`, normals outward.
  TriangleSurface icosphere(const unsigned int levels, const double radius)
  {
    const double    g = (1 + std::sqrt(5.0)) / 2;
    TriangleSurface s;
    s.vertices  = {{-1, g, 0},
                   {1, g, 0},
                   {-1, -g, 0},
                   {1, -g, 0},
                   {0, -1, g},
                   {0, 1, g},
                   {0, -1, -g},
                   {0, 1, -g},
                   {g, 0, -1},
                   {g, 0, 1},
                   {-g, 0, -1},
                   {-g, 0, 1}};
    s.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                   {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                   {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                   {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
    for (auto &t : s.triangles)
      if (dot(face_normal(s, t), s.vertices[t[0]]) < 0)
        std::swap(t[1], t[2]);

    for (unsigned int level = 0; level < levels; ++level)
      {
        std::map<std::pair<unsigned int, unsigned int>, unsigned int> midpoints;
        const auto midpoint = [&](const unsigned int u, const unsigned int v) {
          const auto key = std::minmax(u, v);
          const auto it  = midpoints.find(key);
          if (it != midpoints.end())
            return it->second;
          s.vertices.push_back(0.5 * (s.vertices[u] + s.vertices[v]));
          return midpoints[key] = static_cast<unsigned int>(s.vertices.size() - 1);
        };
        std::vector<std::array<unsigned int, 3>> finer;
        for (const auto &t : s.triangles)
          {
            const unsigned int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]),
                               ca = midpoint(t[2], t[0]);
            finer.insert(finer.end(),
                         {{t[0], ab, ca}, {ab, t[1], bc}, {ca, bc, t[2]}, {ab, bc, ca}});
          }
        s.triangles = finer;
      }
    for (auto &v : s.vertices)
      v = (radius / norm(v)) * v;
    return s;
  }

  /// A cone-like open sheet with its apex at the centre, like a closed valve: `rings` rings
  /// of `sectors` vertices out to radius R, the apex `depth` below the rim, and `wave` giving
  /// it three lobes. Normals point up (+z); depth = wave = 0 is a flat disc in z = 0.
  TriangleSurface valve(const unsigned int rings,
                        const unsigned int sectors,
                        const double       R,
                        const double       depth,
                        const double       wave)
  {
    TriangleSurface s;
    s.vertices.push_back({0, 0, -depth});
    for (unsigned int i = 1; i <= rings; ++i)
      for (unsigned int j = 0; j < sectors; ++j)
        {
          const double f   = double(i) / rings;
          const double phi = 2 * pi * j / sectors;
          const double rho = R * f * (1 + wave * f * std::sin(3 * phi));
          s.vertices.push_back({rho * std::cos(phi),
                                rho * std::sin(phi),
                                -depth * (1 - f) + wave * R * f * f * std::cos(3 * phi)});
        }
    const auto vertex = [&](const unsigned int i, const unsigned int j) {
      return 1 + (i - 1) * sectors + j % sectors;
    };
    for (unsigned int j = 0; j < sectors; ++j)
      s.triangles.push_back({0, vertex(1, j), vertex(1, j + 1)});
    for (unsigned int i = 1; i < rings; ++i)
      for (unsigned int j = 0; j < sectors; ++j)
        {
          s.triangles.push_back({vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1)});
          s.triangles.push_back({vertex(i, j), vertex(i + 1, j + 1), vertex(i, j + 1)});
        }
    return s;
  }

  /// An icosphere displaced along its radii: still star-shaped (checked by the tests that
  /// use it), but with concave and convex regions.
  TriangleSurface bumpy_sphere(const unsigned int levels)
  {
    TriangleSurface s = icosphere(levels, 1);
    for (auto &v : s.vertices)
      v = (1 + 0.25 * std::sin(3 * v[0] + 1) * std::sin(2 * v[1]) + 0.15 * std::cos(4 * v[2])) * v;
    return s;
  }

  Point closest_on_segment(const Point &x, const Point &p, const Point &q)
  {
    const double t = std::clamp(dot(x - p, q - p) / dot(q - p, q - p), 0.0, 1.0);
    return p + t * (q - p);
  }

  /// Barycentric coordinates of the projection of x onto the plane of abc.
  std::array<double, 3> barycentric(const Point &x, const Point &a, const Point &b, const Point &c)
  {
    const Point  n  = cross(b - a, c - a);
    const double l1 = dot(cross(x - a, c - a), n) / dot(n, n);
    const double l2 = dot(cross(b - a, x - a), n) / dot(n, n);
    return {1 - l1 - l2, l1, l2};
  }

  /// Closest point on abc, computed differently from the library: the projection onto the
  /// plane if it falls inside, else the closest of the three edges as segments.
  Point reference_closest(const Point &x, const Point &a, const Point &b, const Point &c)
  {
    const std::array<double, 3> l = barycentric(x, a, b, c);
    if (std::min({l[0], l[1], l[2]}) >= 0)
      return l[0] * a + l[1] * b + l[2] * c;
    Point closest = closest_on_segment(x, a, b);
    for (const Point &candidate : {closest_on_segment(x, b, c), closest_on_segment(x, c, a)})
      if (norm(x - candidate) < norm(x - closest))
        closest = candidate;
    return closest;
  }

  struct Reference
  {
    double distance;
    Point  closest;
    Point  pseudo_normal;
  };

  /// By a loop over every triangle, without the pseudo-normal.
  Reference brute_force_closest(const TriangleSurface &s, const Point &x)
  {
    Reference best{std::numeric_limits<double>::infinity(), {}, {0, 0, 0}};
    for (const auto &t : s.triangles)
      {
        const Point c = reference_closest(x, s.vertices[t[0]], s.vertices[t[1]], s.vertices[t[2]]);
        if (norm(x - c) < best.distance)
          best = {norm(x - c), c, {0, 0, 0}};
      }
    return best;
  }

  /// The closest point c and the angle-weighted
  /// pseudo-normal there from its definition, without the library's classification into
  /// face, edge and vertex: the sum over the triangles that contain c of the angle each
  /// spans around c (2 pi inside, pi on an edge, its corner angle at a vertex) times its
  /// unit normal.
  Reference brute_force(const TriangleSurface &s, const Point &x)
  {
    Reference best = brute_force_closest(s, x);
    for (const auto &t : s.triangles)
      {
        const Point &a = s.vertices[t[0]], &b = s.vertices[t[1]], &c = s.vertices[t[2]];
        if (norm(best.closest - reference_closest(best.closest, a, b, c)) > 1e-12)
          continue;
        const std::array<double, 3> l = barycentric(best.closest, a, b, c);
        const auto                  zeros =
          std::count_if(l.begin(), l.end(), [](double w) { return std::abs(w) < 1e-9; });
        double angle = zeros == 0 ? 2 * pi : pi;
        if (zeros == 2)
          {
            const unsigned int k = std::max_element(l.begin(), l.end()) - l.begin();
            const Point       &p = s.vertices[t[k]], &q = s.vertices[t[(k + 1) % 3]],
                        &r = s.vertices[t[(k + 2) % 3]];
            angle          = std::acos(dot(q - p, r - p) / (norm(q - p) * norm(r - p)));
          }
        const Point n      = face_normal(s, t);
        best.pseudo_normal = best.pseudo_normal + (angle / norm(n)) * n;
      }
    return best;
  }

  /// Generalized winding number (solid angles by Van Oosterom and Strackee): about 1 inside
  /// a closed outward-oriented surface, 0 outside. Independent of any closest point.
  double winding_number(const TriangleSurface &s, const Point &x)
  {
    double total = 0;
    for (const auto &t : s.triangles)
      {
        const Point  a = s.vertices[t[0]] - x, b = s.vertices[t[1]] - x, c = s.vertices[t[2]] - x;
        const double la = norm(a), lb = norm(b), lc = norm(c);
        total += 2 * std::atan2(dot(a, cross(b, c)),
                                la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la);
      }
    return total / (4 * pi);
  }

  std::vector<Point>
    random_points(const std::size_t n, const Point &lo, const Point &hi, const unsigned seed)
  {
    std::mt19937                           rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<Point>                     points(n);
    for (auto &p : points)
      for (unsigned int k = 0; k < 3; ++k)
        p[k] = lo[k] + (hi[k] - lo[k]) * u(rng);
    return points;
  }

  bool all_faces_see_the_origin(const TriangleSurface &s)
  {
    for (const auto &t : s.triangles)
      if (dot(face_normal(s, t), s.vertices[t[0]]) <= 0)
        return false;
    return true;
  }

  void expect_invalid(const TriangleSurface &s, const std::string &named)
  {
    try
      {
        SignedDistance phi(s);
        ADD_FAILURE() << "no exception, expected one naming " << named;
      }
    catch (const std::invalid_argument &e)
      {
        EXPECT_NE(std::string(e.what()).find(named), std::string::npos) << e.what();
      }
  }

  /// Equal to 1e-12 relative, on top of the few units of roundoff of the coordinates (of size
  /// `scale`) that any closest-point computation carries, whatever the distance.
  void expect_same_distance(const double value, const double reference, const double scale)
  {
    EXPECT_NEAR(value,
                reference,
                1e-12 * reference + 8 * std::numeric_limits<double>::epsilon() * scale);
  }

  double seconds_since(const std::chrono::steady_clock::time_point start)
  {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
} // namespace

TEST(SignedDistance, SingleTriangleFaceEdgeAndVertexRegionsOnBothSides)
{
  // The triangle (0,0,0), (1,0,0), (0,1,0): its normal is +z.
  const SignedDistance phi(TriangleSurface{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}});
  const struct
  {
    Point       x;
    double      expected;
    const char *region;
  } cases[] = {
    {{0.25, 0.25, 0.5}, 0.5, "face, above"},
    {{0.25, 0.25, -0.3}, -0.3, "face, below"},
    {{0.2, 0.3, 0}, 0, "on the face"},
    {{0.5, -1, 1}, std::sqrt(2.0), "edge (0,0,0)-(1,0,0), above"},
    {{0.5, -1, -1}, -std::sqrt(2.0), "edge (0,0,0)-(1,0,0), below"},
    {{1, 1, 2}, std::sqrt(4.5), "edge (1,0,0)-(0,1,0), above"},
    {{1, 1, -2}, -std::sqrt(4.5), "edge (1,0,0)-(0,1,0), below"},
    {{-1, 0.5, 0.5}, std::sqrt(1.25), "edge (0,1,0)-(0,0,0), above"},
    {{-1, 0.5, -0.5}, -std::sqrt(1.25), "edge (0,1,0)-(0,0,0), below"},
    {{-1, -2, 2}, 3, "vertex (0,0,0), above"},
    {{-1, -2, -2}, -3, "vertex (0,0,0), below"},
    {{2, -1, 2}, std::sqrt(6.0), "vertex (1,0,0), above"},
    {{2, -1, -2}, -std::sqrt(6.0), "vertex (1,0,0), below"},
    {{-1, 3, 1}, std::sqrt(6.0), "vertex (0,1,0), above"},
    {{-1, 3, -1}, -std::sqrt(6.0), "vertex (0,1,0), below"},
    {{1, 1, 0}, std::sqrt(0.5), "in the plane beyond an edge: (x - c).n = 0 counts as +"},
  };
  for (const auto &c : cases)
    EXPECT_NEAR(phi(c.x), c.expected, 1e-15) << c.region;
}

TEST(SignedDistance, SharpRidgeTakesTheSignOfTheEdgePseudoNormal)
{
  // Two faces meet at the ridge x-axis at 157 degrees between their outward normals
  // (0,-1,0.2) and (0,1,0.2). Above the ridge, at 70 degrees from +z, a point has its
  // closest point on the ridge and is outside, yet lies behind one of the two faces: a
  // face normal would give the wrong sign for one of the tied faces, the edge
  // pseudo-normal (their sum, +z) gives the right one for both.
  const SignedDistance phi(TriangleSurface{{{0, 0, 0}, {1, 0, 0}, {0.5, -0.2, -1}, {0.5, 0.2, -1}},
                                           {{1, 0, 2}, {0, 1, 3}}});
  const double         angle = 70 * pi / 180;
  EXPECT_NEAR(phi({0.5, 0.5 * std::sin(angle), 0.5 * std::cos(angle)}), 0.5, 1e-15);
  EXPECT_NEAR(phi({0.5, -0.5 * std::sin(angle), 0.5 * std::cos(angle)}), 0.5, 1e-15);
  // Between the faces (inside the wedge) the closest point is on a face, distance by hand.
  EXPECT_NEAR(phi({0.5, 0, -0.3}), -0.06 / std::sqrt(1.04), 1e-15);
}

TEST(SignedDistance, SharpSpikeMatchesBruteForceAndWindingNumber)
{
  // A thin tetrahedron: the apex is a vertex where a face normal alone gives wrong signs.
  TriangleSurface spike{{{0, 0, 0}, {0.3, 0, 0}, {0, 0.3, 0}, {0.1, 0.1, 4}},
                        {{0, 1, 2}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}}};
  const Point     centre = {0.1, 0.1, 1};
  for (auto &t : spike.triangles)
    if (dot(face_normal(spike, t), spike.vertices[t[0]] - centre) < 0)
      std::swap(t[1], t[2]);
  const SignedDistance phi(spike);

  std::vector<Point> points = random_points(1000, {-0.5, -0.5, 3.5}, {0.7, 0.7, 4.5}, 1);
  for (const Point &p : random_points(1000, {-0.5, -0.5, -0.5}, {0.8, 0.8, 4.5}, 2))
    points.push_back(p);
  // The spike fills little of those boxes: add points inside it, as random weights of its
  // corners, most near the apex.
  for (const Point &w : random_points(500, {0, 0, 0}, {1, 1, 1}, 3))
    {
      const double apex = 4 * (w[0] + w[1] + w[2]);
      points.push_back((1 / (w[0] + w[1] + w[2] + apex)) *
                       (w[0] * spike.vertices[0] + w[1] * spike.vertices[1] +
                        w[2] * spike.vertices[2] + apex * spike.vertices[3]));
    }
  unsigned int inside = 0;
  for (const Point &x : points)
    {
      const double value     = phi(x);
      const double reference = brute_force_closest(spike, x).distance;
      expect_same_distance(std::abs(value), reference, 4);
      const bool winding_inside = winding_number(spike, x) > 0.5;
      inside += winding_inside;
      if (reference > 1e-9)
        {
          EXPECT_EQ(value < 0, winding_inside) << x[0] << " " << x[1] << " " << x[2];
        }
    }
  EXPECT_GT(inside, 400u); // both sides are exercised
}

TEST(SignedDistance, IcosphereSignAndDistanceWithinTheFacetSagitta)
{
  // A facet with its vertices on the sphere of radius R lies in a plane at distance
  // h = sqrt(R^2 - rho^2) from the centre, rho the facet's circumradius. So the polyhedron
  // lies between the spheres of radii R - delta and R, delta = R - sqrt(R^2 - rho_max^2),
  // and for a point at radius r: r - R <= phi <= r - R + delta outside (r >= R),
  // R - r - delta <= -phi <= R - r inside (r <= R - delta).
  const double          R       = 2;
  const TriangleSurface s       = icosphere(3, R);
  double                rho_max = 0;
  for (const auto &t : s.triangles)
    {
      const Point &a = s.vertices[t[0]], &b = s.vertices[t[1]], &c = s.vertices[t[2]];
      rho_max = std::max(rho_max,
                         norm(b - a) * norm(c - b) * norm(a - c) / (2 * norm(cross(b - a, c - a))));
    }
  const double delta = R - std::sqrt(R * R - rho_max * rho_max);
  ASSERT_LT(delta, 0.01 * R);

  const SignedDistance                   phi(s);
  std::mt19937                           rng(3);
  std::normal_distribution<double>       normal;
  std::uniform_real_distribution<double> radius(0.2 * R, 2 * R);
  double                                 largest_error = 0;
  for (unsigned int i = 0; i < 2000; ++i)
    {
      Point u            = {normal(rng), normal(rng), normal(rng)};
      u                  = (1 / norm(u)) * u;
      const double r     = radius(rng);
      const double value = phi(r * u);
      if (r >= R)
        {
          EXPECT_GE(value, r - R - 1e-14);
          EXPECT_LE(value, r - R + delta + 1e-14);
        }
      else if (r <= R - delta)
        {
          EXPECT_GE(-value, R - r - delta - 1e-14);
          EXPECT_LE(-value, R - r + 1e-14);
        }
      else
        EXPECT_LE(std::abs(value), delta + 1e-14);
      largest_error = std::max(largest_error, std::abs(std::abs(value) - std::abs(r - R)));
    }
  // The bound is attained near facet centres: the test would see a wrong delta.
  EXPECT_GT(largest_error, 0.5 * delta);
}

TEST(SignedDistance, OpenDiscSignFollowsTheNormalAndBeyondTheRimIsTheDistanceToTheRim)
{
  const unsigned int   sectors = 64;
  const double         R       = 1;
  const SignedDistance phi(valve(20, sectors, R, 0, 0));
  // The rim is a polygon inscribed in the circle: it lies between radius R and
  // R cos(pi / sectors), so the distance to it is bracketed by the distances to those
  // circles, and equals the one to the circle at the angles of its vertices.
  const double inner = R * std::cos(pi / sectors);

  std::mt19937                           rng(4);
  std::uniform_real_distribution<double> angle(0, 2 * pi), height(0.01, 1), beyond(0.01, 1),
    over(0, 0.9 * R);
  for (unsigned int i = 0; i < 500; ++i)
    {
      const double a = angle(rng), z = height(rng), rho = over(rng);
      EXPECT_NEAR(phi({rho * std::cos(a), rho * std::sin(a), z}), z, 1e-14);
      EXPECT_NEAR(phi({rho * std::cos(a), rho * std::sin(a), -z}), -z, 1e-14);

      const double r = R + beyond(rng);
      for (const double side : {z, -z, 0.0})
        {
          const double value = phi({r * std::cos(a), r * std::sin(a), side});
          EXPECT_GE(std::abs(value), std::hypot(r - R, side) - 1e-14);
          EXPECT_LE(std::abs(value), std::hypot(r - inner, side) + 1e-14);
          // The rim's pseudo-normal is its face's normal, +z: the sign is that of z, and +
          // in the plane of the disc.
          EXPECT_EQ(value < 0, side < 0);
        }

      const double vertex_angle = 2 * pi * (i % sectors) / sectors;
      EXPECT_NEAR(phi({r * std::cos(vertex_angle), r * std::sin(vertex_angle), z}),
                  std::hypot(r - R, z),
                  1e-14);
    }
}

TEST(SignedDistance, BumpySphereMatchesBruteForceAndWindingNumber)
{
  const TriangleSurface s = bumpy_sphere(4);
  ASSERT_EQ(s.triangles.size(), 5120u);
  ASSERT_TRUE(all_faces_see_the_origin(s)); // star-shaped: closed, no self-intersection
  const SignedDistance phi(s);

  unsigned int inside = 0;
  for (const Point &x : random_points(3000, {-1.6, -1.6, -1.6}, {1.6, 1.6, 1.6}, 5))
    {
      const double value     = phi(x);
      const double reference = brute_force_closest(s, x).distance;
      expect_same_distance(std::abs(value), reference, 1.6);
      const bool winding_inside = winding_number(s, x) > 0.5;
      inside += winding_inside;
      if (reference > 1e-9)
        {
          EXPECT_EQ(value < 0, winding_inside) << x[0] << " " << x[1] << " " << x[2];
        }
    }
  EXPECT_GT(inside, 200u);
  EXPECT_LT(inside, 2800u);
}

TEST(SignedDistance, OpenValveMatchesBruteForce)
{
  const TriangleSurface s = valve(25, 100, 1, 0.4, 0.1);
  ASSERT_EQ(s.triangles.size(), 4900u);
  const SignedDistance phi(s);

  unsigned int signs_compared = 0;
  for (const Point &x : random_points(3000, {-1.5, -1.5, -1}, {1.5, 1.5, 0.8}, 6))
    {
      const double    value     = phi(x);
      const Reference reference = brute_force(s, x);
      expect_same_distance(std::abs(value), reference.distance, 1.5);
      // Skipped: points on the surface, and those beyond the rim on the tangent extension
      // of the rim faces, where (x - c).n is zero and roundoff picks the sign.
      const Point  to_x = x - reference.closest;
      const double side = dot(to_x, reference.pseudo_normal);
      if (std::abs(side) > 1e-9 * norm(to_x) * norm(reference.pseudo_normal))
        {
          ++signs_compared;
          EXPECT_EQ(value < 0, side < 0) << x[0] << " " << x[1] << " " << x[2];
        }
    }
  EXPECT_GT(signs_compared, 2900u);
}

TEST(SignedDistance, ClosestPointsRebuildTheClosestPointAtTheDistance)
{
  // On a curved open valve: the weights are barycentric (sum 1, each in [0, 1]), and the point
  // they rebuild on their triangle lies |phi| from the query point.
  const TriangleSurface s = valve(25, 100, 1, 0.4, 0.1);
  const SignedDistance  phi(s);
  std::mt19937          rng(11);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  std::vector<Point> points;
  for (int i = 0; i < 300; ++i)
    points.push_back({u(rng), u(rng), 0.5 * u(rng)});
  std::vector<SignedDistance::ClosestPoint> closest;
  phi.closest_points(points, closest, 0.3);
  unsigned int near = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    const double d = std::abs(phi(points[i]));
    if (d >= 0.3)
    {
      EXPECT_EQ(closest[i].triangle, -1);
      continue;
    }
    ++near;
    ASSERT_GE(closest[i].triangle, 0);
    const auto &t = s.triangles[unsigned(closest[i].triangle)];
    const auto &w = closest[i].weights;
    EXPECT_NEAR(w[0] + w[1] + w[2], 1, 1e-12);
    Point c{0, 0, 0};
    for (unsigned int j = 0; j < 3; ++j)
    {
      EXPECT_GT(w[j], -1e-9);
      EXPECT_LT(w[j], 1 + 1e-9);
      for (unsigned int k = 0; k < 3; ++k)
        c[k] += w[j] * s.vertices[t[j]][k];
    }
    EXPECT_NEAR(std::hypot(points[i][0] - c[0], points[i][1] - c[1], points[i][2] - c[2]), d, 1e-12);
  }
  EXPECT_GT(near, 30u);
}

TEST(SignedDistance, CutoffAgreesWithTheFullEvaluationWithinTheCutoff)
{
  const SignedDistance     phi(valve(25, 100, 1, 0.4, 0.1));
  const std::vector<Point> points = random_points(5000, {-1.5, -1.5, -1}, {1.5, 1.5, 0.8}, 7);
  const double             cutoff = 0.1;
  std::vector<double>      full, cut;
  phi.evaluate(points, full);
  phi.evaluate(points, cut, cutoff);
  ASSERT_EQ(full.size(), points.size());
  ASSERT_EQ(cut.size(), points.size());

  unsigned int within = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    {
      EXPECT_EQ(full[i], phi(points[i]));
      if (std::abs(full[i]) < cutoff)
        {
          ++within;
          EXPECT_EQ(cut[i], full[i]);
        }
      else
        EXPECT_EQ(cut[i], cutoff);
    }
  EXPECT_GT(within, 200u);
  EXPECT_LT(within, 4000u);
}

TEST(SignedDistance, MoveVerticesTranslatesPhi)
{
  TriangleSurface s = valve(25, 100, 1, 0.4, 0.1);
  SignedDistance  phi(s);
  const Point     shift = {0.3, -0.2, 0.5};
  for (auto &v : s.vertices)
    v = v + shift;
  const std::vector<Point> points = random_points(2000, {-1.5, -1.5, -1}, {1.5, 1.5, 0.8}, 8);
  std::vector<double>      before;
  phi.evaluate(points, before);
  phi.move_vertices(s.vertices);
  for (std::size_t i = 0; i < points.size(); ++i)
    EXPECT_NEAR(phi(points[i] + shift), before[i], 1e-12);
}

TEST(SignedDistance, MoveVerticesMatchesAFreshTreeForADeformationAndAScramble)
{
  const TriangleSurface    original = bumpy_sphere(3);
  SignedDistance           phi(original);
  const std::vector<Point> points = random_points(1000, {-1.6, -1.6, -1.6}, {1.6, 1.6, 1.6}, 9);

  // Smooth and large (refitted), then every vertex somewhere else (rebuilt).
  TriangleSurface deformed = original;
  for (auto &v : deformed.vertices)
    v = {1.5 * v[0] + 0.3 * v[2] * v[2], 0.7 * v[1], v[2] + 0.2 * v[0] * v[1]};
  TriangleSurface scrambled = original;
  std::shuffle(scrambled.vertices.begin(), scrambled.vertices.end(), std::mt19937(10));

  for (const TriangleSurface *moved : {&deformed, &scrambled})
    {
      phi.move_vertices(moved->vertices);
      const SignedDistance fresh(*moved);
      for (const Point &x : points)
        {
          const double reference = brute_force_closest(*moved, x).distance;
          expect_same_distance(std::abs(phi(x)), reference, 2);
          if (moved == &deformed && reference > 1e-9)
            {
              EXPECT_EQ(phi(x) < 0, fresh(x) < 0);
            }
        }
    }
}

TEST(SignedDistance, MoveVerticesRejectsBadCoordinatesAndKeepsThePreviousOnes)
{
  const TriangleSurface s = valve(5, 12, 1, 0.4, 0.1);
  SignedDistance        phi(s);
  const Point           x      = {0.3, 0.2, 0.1};
  const double          before = phi(x);

  EXPECT_THROW(phi.move_vertices({s.vertices.begin(), s.vertices.end() - 1}),
               std::invalid_argument);
  // Collapsing an edge of triangle 7 also collapses its neighbour across that edge: the
  // message names the first of the two.
  const unsigned int u = s.triangles[7][0], v = s.triangles[7][1];
  std::vector<Point> collapsed = s.vertices;
  collapsed[v]                 = collapsed[u];
  const auto has_edge          = [&](const std::array<unsigned int, 3> &t) {
    return std::count(t.begin(), t.end(), u) + std::count(t.begin(), t.end(), v) == 2;
  };
  const auto first =
    std::find_if(s.triangles.begin(), s.triangles.end(), has_edge) - s.triangles.begin();
  try
    {
      phi.move_vertices(collapsed);
      ADD_FAILURE() << "no exception for a collapsed triangle";
    }
  catch (const std::invalid_argument &e)
    {
      EXPECT_NE(std::string(e.what()).find("triangle " + std::to_string(first) + " "),
                std::string::npos)
        << e.what();
    }
  std::vector<Point> infinite = s.vertices;
  infinite[3][1]              = std::numeric_limits<double>::infinity();
  EXPECT_THROW(phi.move_vertices(infinite), std::invalid_argument);
  EXPECT_EQ(phi(x), before);
}

TEST(SignedDistance, InvalidSurfacesThrowNamingTheCulprit)
{
  expect_invalid(TriangleSurface{}, "no triangles");
  expect_invalid(TriangleSurface{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {}}, "no triangles");
  const std::vector<Point> square = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  expect_invalid(TriangleSurface{square, {{0, 1, 2}, {0, 2, 4}}}, "triangle 1 ");
  expect_invalid(TriangleSurface{square, {{0, 1, 2}, {0, 2, 3}, {2, 3, 3}}}, "triangle 2 ");
  expect_invalid(TriangleSurface{{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}, {{0, 1, 2}}}, "triangle 0 ");
  expect_invalid(TriangleSurface{{{0, 0, 0}, {1, 0, 0}, {0, std::nan(""), 0}}, {{0, 1, 2}}},
                 "vertex 2 ");

  const SignedDistance phi(TriangleSurface{square, {{0, 1, 2}, {0, 2, 3}}});
  std::vector<double>  values;
  for (const double cutoff : {0.0, -1.0, std::nan("")})
    EXPECT_THROW(phi.evaluate({{0, 0, 1}}, values, cutoff), std::invalid_argument);
}

TEST(SignedDistance, TimingPerPoint)
{
  // A valve of 2e4 triangles in a box of fluid points; the cutoff is the RIIS band, a few
  // mm for a valve of radius about 12 mm.
  const TriangleSurface s = valve(50, 200, 1, 0.4, 0.1);
  ASSERT_EQ(s.triangles.size(), 19800u);
  const std::vector<Point> points = random_points(100000, {-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5}, 11);
  const double             cutoff = 0.15;

  auto               start = std::chrono::steady_clock::now();
  SignedDistance     phi(s);
  const double       build = seconds_since(start);
  std::vector<Point> moved = s.vertices;
  for (auto &v : moved)
    v[2] += 0.01 * v[0];
  start = std::chrono::steady_clock::now();
  phi.move_vertices(moved);
  const double move = seconds_since(start);
  phi.move_vertices(s.vertices);

  std::vector<double> full, cut;
  start = std::chrono::steady_clock::now();
  phi.evaluate(points, full);
  const double t_full = seconds_since(start);
  start               = std::chrono::steady_clock::now();
  phi.evaluate(points, cut, cutoff);
  const double t_cut = seconds_since(start);

  const std::size_t n_brute   = 200;
  double            brute_sum = 0;
  start                       = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < n_brute; ++i)
    brute_sum += brute_force_closest(s, points[i]).distance;
  const double t_brute = seconds_since(start);

  double tree_sum = 0;
  for (std::size_t i = 0; i < n_brute; ++i)
    tree_sum += std::abs(full[i]);
  EXPECT_NEAR(tree_sum, brute_sum, 1e-10); // the timed loops did the same work

  std::vector<Point> band;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (std::abs(full[i]) < cutoff)
      band.push_back(points[i]);
  std::vector<double> band_phi;
  start = std::chrono::steady_clock::now();
  phi.evaluate(band, band_phi, cutoff);
  const double t_band = seconds_since(start);

  std::printf("[ timing ] %zu triangles: build %.2f ms, move_vertices %.2f ms\n"
              "[ timing ] %zu points (%.1f%% within the cutoff %.2f):\n"
              "[ timing ]   tree, no cutoff  %8.0f ns/point\n"
              "[ timing ]   tree, cutoff     %8.0f ns/point (%.0f ns/point in the band)\n"
              "[ timing ]   brute force      %8.0f ns/point (%zu points)\n",
              s.triangles.size(),
              1e3 * build,
              1e3 * move,
              points.size(),
              100.0 * band.size() / points.size(),
              cutoff,
              1e9 * t_full / points.size(),
              1e9 * t_cut / points.size(),
              1e9 * t_band / band.size(),
              1e9 * t_brute / n_brute,
              n_brute);
}
