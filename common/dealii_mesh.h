#pragma once

#include "scene.h"
#include "tet_mesh.h"

#include <deal.II/base/tensor.h>
#include <deal.II/distributed/fully_distributed_tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/mapping.h>
#include <deal.II/grid/tria.h>

#include <vector>

namespace heart
{
  /// A serial deal.II triangulation with the mesh's vertices in its order, its cells in its order
  /// (material ids kept) and its tagged faces as boundary ids.
  /// The fluid mesh of the scene's case folder (its fluid.msh); a case without one is an
  /// InputError naming the scene's Case/Folder.
  TetMesh read_fluid_case(const SceneSettings &scene);

  /// "(x, y, z) m": where something happened, for messages.
  std::string position_text(const dealii::Tensor<1, 3> &x);

  void build_triangulation(const TetMesh &mesh, dealii::Triangulation<3> &triangulation);

  /// Every rank holds the (setup-time, serial) mesh and keeps its METIS part of it.
  void build_distributed(const TetMesh &mesh, dealii::parallel::fullydistributed::Triangulation<3> &triangulation);

  /// For P1 on a triangulation built by the functions above: the mesh vertex of every locally
  /// relevant DoF (indexed by its position in `relevant`), so that case-folder fields, stored in
  /// mesh vertex order, can be read into and written from distributed vectors.
  std::vector<unsigned int> vertex_of_dof(const dealii::DoFHandler<3> &dofs, const TetMesh &mesh,
                                          const dealii::IndexSet &relevant);

  /// Where a point lies: on the one rank that answers for it (the lowest that holds it), the
  /// DoFs of its cell and its unit coordinates there.
  struct LocatedPoint
  {
    bool                                         mine = false;
    std::vector<dealii::types::global_dof_index> dofs;
    dealii::Point<3>                             unit;
  };
  /// Locates points in the locally owned cells (a setup-time search over cells and points).
  /// A point in no cell of any rank is an InputError naming it.
  std::vector<LocatedPoint> locate_points(const dealii::DoFHandler<3> &dofs, const dealii::Mapping<3> &mapping,
                                          const std::vector<dealii::Point<3>> &points);
} // namespace heart
