#pragma once

#include "tet_mesh.h"

#include <gmsh.h>

namespace heart::occ
{
  /// OpenCASCADE volumes of the current gmsh model, in millimetres. The boolean operations
  /// consume both arguments; copy() a shape that is needed again.
  using Shape = gmsh::vectorpair;

  Shape ellipsoid(const Point3 &centre, const Point3 &semi_axes);
  Shape cylinder(const Point3 &base, const Point3 &axis, double radius);
  Shape box(const Point3 &lower, const Point3 &upper);
  Shape copy(const Shape &shape);

  Shape fuse(const Shape &a, const Shape &b);
  Shape cut(const Shape &a, const Shape &b);
  Shape intersect(const Shape &a, const Shape &b);

  /// The single volume a construction must end with; throws naming `what` otherwise.
  int single_volume(const Shape &shape, const std::string &what);
} // namespace heart::occ
