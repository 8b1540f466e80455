#include "ale_link.h"

#include "fluid_domain.h"

#include <algorithm>
#include <map>

namespace heart::mechanics
{
  AleLink::AleLink(coupling::Coupling &coupling, const FluidDynamics &fluid, unsigned int sigma)
    : link(coupling)
  {
    const SimplexSpace             &space    = fluid.solution_space();
    const TetMesh                  &mesh     = space.mesh().mesh();
    const std::vector<unsigned int> on_sigma = face_vertices(mesh, sigma);
    // The vertices of this rank's cells (by mesh id), and the owned ones on Σ.
    std::map<unsigned int, std::pair<PetscInt, bool>> local; // id -> first DoF, owned
    for (const auto &cell : fluid.local_cells())
      for (unsigned int v = 0; v < 4; ++v)
      {
        const auto dof = cell->vertex_dof_index(v, 0);
        local[mesh.cells[cell->id().get_coarse_cell_id()][v]] = {PetscInt(dof), space.owned().is_element(dof)};
      }
    std::map<unsigned int, unsigned int> position;
    std::vector<coupling::Point>         points, wall_points;
    std::vector<char>                    owned;
    std::vector<long>                    ids, wall_ids;
    for (const auto &[id, dof] : local)
    {
      position[id] = unsigned(points.size());
      const auto &x = mesh.points[id];
      points.push_back({{x[0], x[1], x[2]}});
      owned.push_back(dof.second);
      ids.push_back(id);
      if (dof.second && std::binary_search(on_sigma.begin(), on_sigma.end(), id))
      {
        wall_points.push_back(points.back());
        wall_ids.push_back(id);
        wall_dofs.push_back(dof.first);
      }
    }
    for (const auto &cell : fluid.local_cells())
      for (unsigned int v = 0; v < 4; ++v)
        cell_vertex.push_back(position.at(mesh.cells[cell->id().get_coarse_cell_id()][v]));
    const double shortest = statistics(mesh).h_min;
    link.add_mesh("sigma", wall_points, std::vector<char>(wall_points.size(), 1), wall_ids, shortest);
    link.add_mesh("fluid", points, owned, ids, shortest);
    for (const auto &c : coupling::fluid_domain_channels())
      link.add_channel(c);
  }

  void AleLink::send_wall(long step, const dealii::PETScWrappers::MPI::Vector &wall)
  {
    std::vector<double> values;
    values.reserve(3 * wall_dofs.size());
    for (const PetscInt dof : wall_dofs)
      for (PetscInt c = 0; c < 3; ++c)
        values.push_back(wall(dof + c));
    link.send("d_Sigma", step, 0, values);
  }

  std::vector<dealii::Tensor<1, 3>> AleLink::receive_lifting(long step)
  {
    std::vector<double> values;
    link.receive("d_ALE", step, 0, values);
    std::vector<dealii::Tensor<1, 3>> d(cell_vertex.size());
    for (std::size_t i = 0; i < cell_vertex.size(); ++i)
      for (unsigned int c = 0; c < 3; ++c)
        d[i][c] = values[3 * cell_vertex[i] + c];
    return d;
  }
} // namespace heart::mechanics
