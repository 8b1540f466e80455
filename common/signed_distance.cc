#include "signed_distance.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <tuple>

namespace heart
{
  namespace
  {
    using Point = SignedDistance::Point;

    // Small enough for the tree to prune well, large enough that a leaf's box test pays
    // for several triangle tests.
    constexpr unsigned int leaf_size = 4;

    // A median split halves the triangles at each level, so the traversal stack never
    // holds more than depth + 1 entries: 64 suffices for any unsigned int count.
    constexpr unsigned int stack_size = 64;

    constexpr unsigned int no_slot = std::numeric_limits<unsigned int>::max();

    Point operator-(const Point &a, const Point &b)
    {
      return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    }

    Point operator+(const Point &a, const Point &b)
    {
      return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
    }

    Point operator*(const Point &a, const double s)
    {
      return {a[0] * s, a[1] * s, a[2] * s};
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

    /// The Voronoi region of a triangle that holds the closest point: the face, vertex
    /// `corner`, or the edge from corner `corner` to the next.
    enum class Feature : unsigned char
    {
      face,
      vertex,
      edge
    };

    struct TriangleHit
    {
      Point         point;
      Feature       feature;
      unsigned char corner;
    };

    // Closest point on triangle abc, Ericson, Real-Time Collision Detection (2005), section
    // 5.1.5: the point's Voronoi region is found from the signs of a few dot products, so
    // only the winning region's point is computed. The region is kept for the pseudo-normal.
    TriangleHit closest_on_triangle(const Point &p, const Point &a, const Point &b, const Point &c)
    {
      const Point  ab   = b - a;
      const Point  ac   = c - a;
      const Point  ap   = p - a;
      const double a_ab = dot(ab, ap);
      const double a_ac = dot(ac, ap);
      if (a_ab <= 0 && a_ac <= 0)
        return {a, Feature::vertex, 0};

      const Point  bp   = p - b;
      const double b_ab = dot(ab, bp);
      const double b_ac = dot(ac, bp);
      if (b_ab >= 0 && b_ac <= b_ab)
        return {b, Feature::vertex, 1};

      // v_a, v_b, v_c: barycentric coordinates of p's projection times |ab x ac|^2; one
      // that is not positive puts the projection beyond the opposite edge.
      const double v_c = a_ab * b_ac - b_ab * a_ac;
      if (v_c <= 0 && a_ab >= 0 && b_ab <= 0)
        return {a + ab * (a_ab / (a_ab - b_ab)), Feature::edge, 0};

      const Point  cp   = p - c;
      const double c_ab = dot(ab, cp);
      const double c_ac = dot(ac, cp);
      if (c_ac >= 0 && c_ab <= c_ac)
        return {c, Feature::vertex, 2};

      const double v_b = c_ab * a_ac - a_ab * c_ac;
      if (v_b <= 0 && a_ac >= 0 && c_ac <= 0)
        return {a + ac * (a_ac / (a_ac - c_ac)), Feature::edge, 2};

      const double v_a    = b_ab * c_ac - c_ab * b_ac;
      const double b_to_c = b_ac - b_ab;
      const double c_to_b = c_ab - c_ac;
      if (v_a <= 0 && b_to_c >= 0 && c_to_b >= 0)
        return {b + (c - b) * (b_to_c / (b_to_c + c_to_b)), Feature::edge, 1};

      const double scale = 1 / (v_a + v_b + v_c);
      return {a + ab * (v_b * scale) + ac * (v_c * scale), Feature::face, 0};
    }

    double box_distance_squared(const Point &lo, const Point &hi, const Point &x)
    {
      double d2 = 0;
      for (unsigned int k = 0; k < 3; ++k)
        {
          const double outside = std::max({lo[k] - x[k], 0.0, x[k] - hi[k]});
          d2 += outside * outside;
        }
      return d2;
    }

    double half_surface_area(const Point &lo, const Point &hi)
    {
      const Point e = hi - lo;
      return e[0] * e[1] + e[1] * e[2] + e[2] * e[0];
    }

    void include(Point &lo, Point &hi, const Point &p)
    {
      for (unsigned int k = 0; k < 3; ++k)
        {
          lo[k] = std::min(lo[k], p[k]);
          hi[k] = std::max(hi[k], p[k]);
        }
    }

    Point empty_lo()
    {
      const double inf = std::numeric_limits<double>::infinity();
      return {inf, inf, inf};
    }

    Point empty_hi()
    {
      const double inf = std::numeric_limits<double>::infinity();
      return {-inf, -inf, -inf};
    }

    void check_finite(const std::vector<Point> &vertices)
    {
      for (std::size_t i = 0; i < vertices.size(); ++i)
        for (const double v : vertices[i])
          if (!std::isfinite(v))
            throw std::invalid_argument("SignedDistance: vertex " + std::to_string(i) +
                                        " has a non-finite coordinate");
    }

    void check_indices(const std::vector<std::array<unsigned int, 3>> &triangles,
                       const std::size_t                               n_vertices)
    {
      if (triangles.empty())
        throw std::invalid_argument("SignedDistance: the surface has no triangles");
      for (std::size_t t = 0; t < triangles.size(); ++t)
        for (const unsigned int v : triangles[t])
          if (v >= n_vertices)
            throw std::invalid_argument(
              "SignedDistance: triangle " + std::to_string(t) + " has vertex index " +
              std::to_string(v) + ", but there are " + std::to_string(n_vertices) + " vertices");
    }

    /// Numbers the edges (a pair of vertices, whatever the orientation) so the faces that
    /// share an edge share its pseudo-normal.
    std::vector<std::array<unsigned int, 3>>
      number_edges(const std::vector<std::array<unsigned int, 3>> &triangles, unsigned int &n_edges)
    {
      std::vector<std::tuple<unsigned int, unsigned int, std::size_t>> ends;
      ends.reserve(3 * triangles.size());
      for (std::size_t t = 0; t < triangles.size(); ++t)
        for (unsigned int k = 0; k < 3; ++k)
          {
            const unsigned int u = triangles[t][k];
            const unsigned int v = triangles[t][(k + 1) % 3];
            ends.emplace_back(std::min(u, v), std::max(u, v), 3 * t + k);
          }
      std::sort(ends.begin(), ends.end());

      std::vector<std::array<unsigned int, 3>> edges(triangles.size());
      n_edges = 0;
      for (std::size_t i = 0; i < ends.size(); ++i)
        {
          if (i == 0 || std::get<0>(ends[i]) != std::get<0>(ends[i - 1]) ||
              std::get<1>(ends[i]) != std::get<1>(ends[i - 1]))
            ++n_edges;
          const std::size_t corner      = std::get<2>(ends[i]);
          edges[corner / 3][corner % 3] = n_edges - 1;
        }
      return edges;
    }
  } // namespace

  struct SignedDistance::Hit
  {
    double       distance_squared;
    unsigned int slot;
    TriangleHit  closest;
  };

  SignedDistance::SignedDistance(const TriangleSurface &surface)
    : triangles(surface.triangles)
    , vertices(surface.vertices)
  {
    check_indices(triangles, vertices.size());
    check_finite(vertices);
    triangle_edges = number_edges(triangles, n_edges);
    normals        = compute_normals(vertices);
    build_tree();
  }

  SignedDistance::Normals
    SignedDistance::compute_normals(const std::vector<Point> &new_vertices) const
  {
    Normals n;
    n.face.resize(triangles.size());
    n.edge.assign(n_edges, Point{0, 0, 0});
    n.vertex.assign(new_vertices.size(), Point{0, 0, 0});
    for (std::size_t t = 0; t < triangles.size(); ++t)
      {
        const std::array<Point, 3> p           = {new_vertices[triangles[t][0]],
                                                  new_vertices[triangles[t][1]],
                                                  new_vertices[triangles[t][2]]};
        const Point                area_normal = cross(p[1] - p[0], p[2] - p[0]);
        const double               longest     = std::max({dot(p[1] - p[0], p[1] - p[0]),
                                                           dot(p[2] - p[1], p[2] - p[1]),
                                                           dot(p[0] - p[2], p[0] - p[2])});
        // Below a few roundoff units of the longest edge squared, the normal's direction is
        // noise, and with it the sign of every point near the triangle.
        if (!(norm(area_normal) > 8 * std::numeric_limits<double>::epsilon() * longest))
          throw std::invalid_argument("SignedDistance: triangle " + std::to_string(t) +
                                      " is degenerate (zero area)");
        n.face[t] = area_normal * (1 / norm(area_normal));

        for (unsigned int k = 0; k < 3; ++k)
          {
            n.edge[triangle_edges[t][k]] = n.edge[triangle_edges[t][k]] + n.face[t];
            const Point  u               = p[(k + 1) % 3] - p[k];
            const Point  w               = p[(k + 2) % 3] - p[k];
            const double angle           = std::atan2(norm(cross(u, w)), dot(u, w));
            n.vertex[triangles[t][k]]    = n.vertex[triangles[t][k]] + n.face[t] * angle;
          }
      }
    return n;
  }

  void SignedDistance::move_vertices(const std::vector<Point> &new_vertices)
  {
    if (new_vertices.size() != vertices.size())
      throw std::invalid_argument(
        "SignedDistance::move_vertices: " + std::to_string(new_vertices.size()) +
        " vertices for a surface of " + std::to_string(vertices.size()));
    check_finite(new_vertices);
    Normals new_normals = compute_normals(new_vertices); // may throw: nothing changed yet
    vertices            = new_vertices;
    normals             = std::move(new_normals);

    // Refit, a quarter of a rebuild's cost: a valve moves a fraction of a triangle per step,
    // so the leaves stay compact; rebuild only once their boxes have doubled relative to the
    // whole, as a stale tree costs query time, never correctness.
    refit_tree();
    if (leaf_area_ratio() > 2 * built_leaf_area_ratio)
      build_tree();
  }

  void SignedDistance::build_tree()
  {
    const auto         n = static_cast<unsigned int>(triangles.size());
    std::vector<Point> centroids(n);
    for (unsigned int t = 0; t < n; ++t)
      centroids[t] =
        (vertices[triangles[t][0]] + vertices[triangles[t][1]] + vertices[triangles[t][2]]) *
        (1.0 / 3);

    slot_triangle.resize(n);
    std::iota(slot_triangle.begin(), slot_triangle.end(), 0u);
    nodes.clear();
    nodes.reserve(2 * n); // a bound: at most n leaves, so at most 2n - 1 nodes
    build_node(0, n, centroids);
    refit_tree();
    built_leaf_area_ratio = leaf_area_ratio();
  }

  void SignedDistance::build_node(const unsigned int        begin,
                                  const unsigned int        end,
                                  const std::vector<Point> &centroids)
  {
    const auto self = static_cast<unsigned int>(nodes.size());
    nodes.push_back({{}, begin, end - begin});
    if (end - begin <= leaf_size)
      return;

    Point lo = empty_lo(), hi = empty_hi();
    for (unsigned int s = begin; s < end; ++s)
      include(lo, hi, centroids[slot_triangle[s]]);
    const Point extent = hi - lo;
    const auto  axis =
      static_cast<unsigned int>(std::max_element(extent.begin(), extent.end()) - extent.begin());

    const unsigned int middle = begin + (end - begin) / 2;
    std::nth_element(slot_triangle.begin() + begin,
                     slot_triangle.begin() + middle,
                     slot_triangle.begin() + end,
                     [&](const unsigned int s, const unsigned int t) {
                       return centroids[s][axis] < centroids[t][axis];
                     });
    nodes[self].count = 0;
    build_node(begin, middle, centroids);
    nodes[self].offset = static_cast<unsigned int>(nodes.size());
    build_node(middle, end, centroids);
  }

  void SignedDistance::refit_tree()
  {
    corners.resize(slot_triangle.size());
    for (std::size_t s = 0; s < slot_triangle.size(); ++s)
      {
        const std::array<unsigned int, 3> &t = triangles[slot_triangle[s]];
        corners[s]                           = {vertices[t[0]], vertices[t[1]], vertices[t[2]]};
      }

    // Children follow their parent in depth-first order: a backward sweep sees them first.
    for (std::size_t i = nodes.size(); i-- > 0;)
      {
        Node &node = nodes[i];
        node.box   = {empty_lo(), empty_hi()};
        if (node.count > 0)
          for (unsigned int s = node.offset; s < node.offset + node.count; ++s)
            for (const Point &p : {corners[s].a, corners[s].b, corners[s].c})
              include(node.box.lo, node.box.hi, p);
        else
          for (const Node *child : {&nodes[i + 1], &nodes[node.offset]})
            {
              include(node.box.lo, node.box.hi, child->box.lo);
              include(node.box.lo, node.box.hi, child->box.hi);
            }
      }
  }

  /// How much the leaves' boxes overlap and bulge, independent of the surface's scale.
  double SignedDistance::leaf_area_ratio() const
  {
    double leaves = 0;
    for (const Node &node : nodes)
      if (node.count > 0)
        leaves += half_surface_area(node.box.lo, node.box.hi);
    return leaves / half_surface_area(nodes[0].box.lo, nodes[0].box.hi);
  }

  SignedDistance::Hit SignedDistance::nearest(const Point &x,
                                              const double max_distance_squared) const
  {
    struct Pending
    {
      unsigned int node;
      double       distance_squared;
    };
    std::array<Pending, stack_size> stack;
    unsigned int                    top = 0;

    const auto to_search = [&](const unsigned int i) {
      return Pending{i, box_distance_squared(nodes[i].box.lo, nodes[i].box.hi, x)};
    };

    Hit best{max_distance_squared, no_slot, {}};
    stack[top++] = to_search(0);
    while (top > 0)
      {
        const Pending pending = stack[--top];
        if (pending.distance_squared >= best.distance_squared)
          continue;
        const Node &node = nodes[pending.node];
        if (node.count > 0)
          {
            for (unsigned int s = node.offset; s < node.offset + node.count; ++s)
              {
                const TriangleHit hit =
                  closest_on_triangle(x, corners[s].a, corners[s].b, corners[s].c);
                const Point d = x - hit.point;
                if (dot(d, d) < best.distance_squared)
                  best = {dot(d, d), s, hit};
              }
            continue;
          }
        // Nearer child last, so it is searched first and tightens the bound for the other.
        Pending first  = to_search(pending.node + 1);
        Pending second = to_search(node.offset);
        if (first.distance_squared < second.distance_squared)
          std::swap(first, second);
        for (const Pending &child : {first, second})
          if (child.distance_squared < best.distance_squared)
            stack[top++] = child;
      }
    return best;
  }

  double SignedDistance::signed_distance(const Point &x, const Hit &hit) const
  {
    const unsigned int t      = slot_triangle[hit.slot];
    const unsigned int k      = hit.closest.corner;
    const Point       &normal = hit.closest.feature == Feature::face ? normals.face[t]
                                : hit.closest.feature == Feature::vertex
                                  ? normals.vertex[triangles[t][k]]
                                  : normals.edge[triangle_edges[t][k]];
    const double       d      = std::sqrt(hit.distance_squared);
    return dot(x - hit.closest.point, normal) < 0 ? -d : d;
  }

  double SignedDistance::operator()(const Point &x) const
  {
    return signed_distance(x, nearest(x, std::numeric_limits<double>::infinity()));
  }

  void SignedDistance::evaluate(const std::vector<Point> &points,
                                std::vector<double>      &phi,
                                const double              cutoff) const
  {
    if (!(cutoff > 0))
      throw std::invalid_argument("SignedDistance::evaluate: cutoff must be positive, not " +
                                  std::to_string(cutoff));
    phi.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
      {
        const Hit hit = nearest(points[i], cutoff * cutoff);
        phi[i]        = hit.slot == no_slot ? cutoff : signed_distance(points[i], hit);
      }
  }

  void SignedDistance::closest_points(const std::vector<Point> &points, std::vector<ClosestPoint> &out,
                                      const double cutoff) const
  {
    if (!(cutoff > 0))
      throw std::invalid_argument("SignedDistance::closest_points: cutoff must be positive, not " + std::to_string(cutoff));
    out.assign(points.size(), ClosestPoint());
    for (std::size_t i = 0; i < points.size(); ++i)
      {
        const Hit hit = nearest(points[i], cutoff * cutoff);
        if (hit.slot == no_slot)
          continue;
        const unsigned int t = slot_triangle[hit.slot];
        const Point       &a = vertices[triangles[t][0]], &b = vertices[triangles[t][1]], &c = vertices[triangles[t][2]];
        // The closest point lies on the triangle: its coordinates from the 2 x 2 normal equations.
        const Point  e0 = b - a, e1 = c - a, r = hit.closest.point - a;
        const double d00 = dot(e0, e0), d01 = dot(e0, e1), d11 = dot(e1, e1), d20 = dot(r, e0), d21 = dot(r, e1);
        const double det = d00 * d11 - d01 * d01;
        const double w1 = (d11 * d20 - d01 * d21) / det, w2 = (d00 * d21 - d01 * d20) / det;
        out[i]           = {int(t), {1 - w1 - w2, w1, w2}};
      }
  }
} // namespace heart
