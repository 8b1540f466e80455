#pragma once

#include <array>
#include <limits>
#include <vector>

namespace heart
{
  /// A triangulated surface, open (a valve leaflet) or closed. The triangles must be
  /// consistently oriented: the sign of the distance follows their right-hand-rule normals.
  struct TriangleSurface
  {
    std::vector<std::array<double, 3>>       vertices;
    std::vector<std::array<unsigned int, 3>> triangles;
  };

  /// Signed distance phi(x) from a triangulated surface, for the immersed valve surfaces of
  /// the RIIS method: the distance is exact (the closest point on the triangles, not an
  /// interpolation), the sign is positive on the side the triangle normals point to. A
  /// bounding-volume hierarchy makes a query near the surface cost O(log n) in the number
  /// of triangles; far from it many triangles are nearly as close and a query costs more,
  /// unless a cutoff prunes them, so that points outside the band cost least of all.
  ///
  /// The sign is that of (x - c).n, with c the closest point and n the angle-weighted
  /// pseudo-normal of the closest face, edge or vertex (Baerentzen and Aanaes, IEEE TVCG
  /// 11(3), 2005): it is correct for every point of a closed manifold surface, and for every
  /// point of an open manifold surface (each edge on one or two faces) whose closest point
  /// is not on its boundary. The pseudo-normal of a boundary edge is its single face normal,
  /// that of a boundary vertex the angle-weighted normal of its faces; so a point whose
  /// closest point is on the rim takes the side of the plane of the rim faces. The zero
  /// level set of phi therefore continues beyond the rim as the tangent extension of the
  /// surface, across which phi jumps from -d to +d; |phi| is continuous everywhere. Where
  /// (x - c).n is exactly zero (on that extension, or on the surface) phi is +d.
  ///
  /// The const members have no mutable state, so threads may query one object concurrently.
  /// Query points must be finite.
  class SignedDistance
  {
  public:
    using Point = std::array<double, 3>;

    /// Builds the tree. Throws std::invalid_argument, naming the triangle or vertex, for a
    /// surface without triangles, a vertex index out of range, a degenerate (zero-area)
    /// triangle or a non-finite coordinate.
    explicit SignedDistance(const TriangleSurface &surface);

    /// New coordinates for the same topology (a moving valve). Validated like the
    /// constructor; on a throw the object keeps its previous coordinates.
    void move_vertices(const std::vector<Point> &vertices);

    /// Exact phi(x), however far x is.
    double operator()(const Point &x) const;

    /// phi[i] = phi(points[i]), the same value as operator() for points closer than
    /// `cutoff`. Points at a distance of at least `cutoff` get +cutoff: the search skips every
    /// part of the tree beyond the cutoff, and their sign is not computed, as it would need
    /// the closest feature that search avoids. Throws std::invalid_argument unless cutoff > 0.
    void evaluate(const std::vector<Point> &points,
                  std::vector<double>      &phi,
                  double                    cutoff = std::numeric_limits<double>::infinity()) const;

    /// Where the closest point of the surface lies: its triangle (an index into the surface's
    /// triangles; -1 for a point at least `cutoff` away) and its barycentric coordinates in it
    /// (the valve velocity of the RIIS method interpolates there).
    struct ClosestPoint
    {
      int                   triangle = -1;
      std::array<double, 3> weights{};
    };
    void closest_points(const std::vector<Point> &points, std::vector<ClosestPoint> &out, double cutoff) const;

  private:
    struct Box
    {
      Point lo, hi;
    };

    /// Nodes are stored depth first: an internal node's first child is the next node.
    struct Node
    {
      Box          box;
      unsigned int offset; // leaf: first slot; internal node: index of the second child
      unsigned int count;  // triangles in a leaf, 0 for an internal node
    };

    /// Corner coordinates of a triangle, copied in tree order so a leaf is contiguous.
    struct Corners
    {
      Point a, b, c;
    };

    struct Normals
    {
      std::vector<Point> face;   // unit, per triangle
      std::vector<Point> edge;   // sum of the unit normals of the faces on the edge
      std::vector<Point> vertex; // angle-weighted sum of the unit normals around the vertex
    };

    struct Hit;

    std::vector<std::array<unsigned int, 3>> triangles;
    std::vector<std::array<unsigned int, 3>> triangle_edges; // edge k joins corners k, k+1
    unsigned int                             n_edges;
    std::vector<Point>                       vertices;
    Normals                                  normals;

    std::vector<Node>         nodes;
    std::vector<unsigned int> slot_triangle; // triangle of each tree slot
    std::vector<Corners>      corners;       // per tree slot
    double                    built_leaf_area_ratio;

    Normals compute_normals(const std::vector<Point> &new_vertices) const;
    void    build_tree();
    void    build_node(unsigned int begin, unsigned int end, const std::vector<Point> &centroids);
    void    refit_tree();
    double  leaf_area_ratio() const;
    Hit     nearest(const Point &x, double max_distance_squared) const;
    double  signed_distance(const Point &x, const Hit &hit) const;
  };
} // namespace heart
