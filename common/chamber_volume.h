#pragma once

#include "tet_mesh.h"

#include <vector>

namespace heart
{
  using Triangle = std::array<unsigned int, 3>;

  /// The faces with this boundary id, oriented so that their normals point out of the mesh's
  /// cells (for the endocardium of a wall: into the cavity).
  std::vector<Triangle> oriented_faces(const TetMesh &mesh, unsigned int boundary_id);

  /// Volume enclosed by a surface whose triangles are consistently oriented, by the divergence
  /// theorem: V = (1/3) ∮ x·n = (1/6) Σ det(x_a, x_b, x_c). Open boundary loops (the base of a
  /// ventricle, the valve and vessel sections of a chamber) are closed by a fan to the loop's
  /// centroid, which is exact for a planar loop. `points` may be the deformed coordinates.
  /// The sign follows the orientation; for faces from oriented_faces() of a wall the cavity
  /// volume is the negative of the result.
  double enclosed_volume(const std::vector<Point3> &points, const std::vector<Triangle> &triangles);
} // namespace heart
