#include "occ_shapes.h"

#include "errors.h"

namespace heart::occ
{
  Shape ellipsoid(const Point3 &c, const Point3 &semi)
  {
    const int sphere = gmsh::model::occ::addSphere(c[0], c[1], c[2], 1.0);
    Shape     s{{3, sphere}};
    gmsh::model::occ::dilate(s, c[0], c[1], c[2], semi[0], semi[1], semi[2]);
    return s;
  }

  Shape cylinder(const Point3 &b, const Point3 &axis, double radius)
  {
    return {{3, gmsh::model::occ::addCylinder(b[0], b[1], b[2], axis[0], axis[1], axis[2], radius)}};
  }

  Shape box(const Point3 &lo, const Point3 &hi)
  {
    return {{3, gmsh::model::occ::addBox(lo[0], lo[1], lo[2], hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2])}};
  }

  Shape copy(const Shape &shape)
  {
    Shape out;
    gmsh::model::occ::copy(shape, out);
    return out;
  }

  Shape fuse(const Shape &a, const Shape &b)
  {
    Shape                         out;
    std::vector<gmsh::vectorpair> map;
    gmsh::model::occ::fuse(a, b, out, map);
    return out;
  }

  Shape cut(const Shape &a, const Shape &b)
  {
    Shape                         out;
    std::vector<gmsh::vectorpair> map;
    gmsh::model::occ::cut(a, b, out, map);
    return out;
  }

  Shape intersect(const Shape &a, const Shape &b)
  {
    Shape                         out;
    std::vector<gmsh::vectorpair> map;
    gmsh::model::occ::intersect(a, b, out, map);
    return out;
  }

  int single_volume(const Shape &shape, const std::string &what)
  {
    int n = 0, tag = -1;
    for (const auto &[dim, t] : shape)
      if (dim == 3)
        ++n, tag = t;
    if (n != 1)
      throw InputError("geometry: the " + what + " is made of " + std::to_string(n) +
                       " pieces instead of one; check its dimensions");
    return tag;
  }
} // namespace heart::occ
