#pragma once

#include "tet_mesh.h"

#include <deal.II/distributed/fully_distributed_tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/grid/tria.h>

#include <vector>

namespace heart
{
  /// A serial deal.II triangulation with the mesh's vertices in its order, its cells in its order
  /// (material ids kept) and its tagged faces as boundary ids.
  void build_triangulation(const TetMesh &mesh, dealii::Triangulation<3> &triangulation);

  /// Every rank holds the (setup-time, serial) mesh and keeps its METIS part of it.
  void build_distributed(const TetMesh &mesh, dealii::parallel::fullydistributed::Triangulation<3> &triangulation);

  /// For P1 on a triangulation built by the functions above: the mesh vertex of every locally
  /// relevant DoF (indexed by its position in `relevant`), so that case-folder fields, stored in
  /// mesh vertex order, can be read into and written from distributed vectors.
  std::vector<unsigned int> vertex_of_dof(const dealii::DoFHandler<3> &dofs, const TetMesh &mesh,
                                          const dealii::IndexSet &relevant);
} // namespace heart
