#include "dealii_mesh.h"

#include <cmath>

#include <filesystem>
#include <sstream>

#include "errors.h"

#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/tria_description.h>

#include <deal.II/fe/fe.h>

#include <limits>
#include <string>

namespace heart
{
  TetMesh read_fluid_case(const SceneSettings &scene)
  {
    const std::string file = scene.case_folder + "/fluid.msh";
    if (!std::filesystem::exists(file))
      throw InputError(scene.file, "Case/Folder", scene.case_folder, "has no fluid.msh (a fluid case, docs/geometry.md)");
    return read_mesh(file, {});
  }

  std::string position_text(const dealii::Tensor<1, 3> &x)
  {
    std::ostringstream s;
    s << "(" << x[0] << ", " << x[1] << ", " << x[2] << ") m";
    return s.str();
  }

  void build_triangulation(const TetMesh &mesh, dealii::Triangulation<3> &triangulation)
  {
    std::vector<dealii::Point<3>> vertices;
    vertices.reserve(mesh.points.size());
    for (const Point3 &p : mesh.points)
      vertices.emplace_back(p[0], p[1], p[2]);
    std::vector<dealii::CellData<3>> cells(mesh.cells.size());
    for (std::size_t c = 0; c < mesh.cells.size(); ++c)
    {
      cells[c].vertices    = {mesh.cells[c][0], mesh.cells[c][1], mesh.cells[c][2], mesh.cells[c][3]};
      cells[c].material_id = mesh.materials[c];
    }
    dealii::SubCellData faces;
    faces.boundary_quads.resize(mesh.faces.size());
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    {
      faces.boundary_quads[f].vertices    = {mesh.faces[f][0], mesh.faces[f][1], mesh.faces[f][2]};
      faces.boundary_quads[f].boundary_id = mesh.face_ids[f];
    }
    triangulation.create_triangulation(vertices, cells, faces);
  }

  void build_distributed(const TetMesh &mesh, dealii::parallel::fullydistributed::Triangulation<3> &triangulation)
  {
    dealii::Triangulation<3> serial;
    build_triangulation(mesh, serial);
    dealii::GridTools::partition_triangulation(
      dealii::Utilities::MPI::n_mpi_processes(triangulation.get_communicator()), serial);
    triangulation.create_triangulation(dealii::TriangulationDescription::Utilities::create_description_from_triangulation(
      serial, triangulation.get_communicator()));
  }

  std::vector<unsigned int> vertex_of_dof(const dealii::DoFHandler<3> &dofs, const TetMesh &mesh,
                                          const dealii::IndexSet &relevant)
  {
    constexpr unsigned int    none = std::numeric_limits<unsigned int>::max();
    std::vector<unsigned int> vertex(relevant.n_elements(), none);
    // The coarse cell id of a cell is its index in the serial mesh, and its vertices keep the
    // mesh's order, so local vertex v of the cell is mesh.cells[id][v].
    for (const auto &cell : dofs.active_cell_iterators())
    {
      if (cell->is_artificial())
        continue;
      const auto coarse = cell->id().get_coarse_cell_id();
      for (unsigned int v = 0; v < 4; ++v)
        vertex[relevant.index_within_set(cell->vertex_dof_index(v, 0))] = mesh.cells[coarse][v];
    }
    for (unsigned int v : vertex)
      if (v == none)
        throw RunError("vertex_of_dof: a locally relevant DoF is on no local cell (not a P1 DoFHandler?)");
    return vertex;
  }
  std::vector<LocatedPoint> locate_points(const dealii::DoFHandler<3> &dofs, const dealii::Mapping<3> &mapping,
                                          const std::vector<dealii::Point<3>> &points)
  {
    const MPI_Comm comm = dofs.get_communicator();
    const int      rank = dealii::Utilities::MPI::this_mpi_process(comm);
    const int      none = std::numeric_limits<int>::max();
    std::vector<LocatedPoint> located(points.size());
    std::vector<int>          holder(points.size(), none), first(points.size());
    for (const auto &cell : dofs.active_cell_iterators())
      if (cell->is_locally_owned())
        for (std::size_t k = 0; k < points.size(); ++k)
          if (holder[k] == none)
          {
            dealii::Point<3> u;
            try
            {
              u = mapping.transform_real_to_unit_cell(cell, points[k]);
            }
            catch (const dealii::Mapping<3>::ExcTransformationFailed &)
            {
              continue; // far outside this cell
            }
            // A loose tolerance: benchmark points on a curved boundary (an apex) lie on the
            // faceted surface only up to round-off of the mesh generator.
            if (cell->reference_cell().contains_point(u, 1e-6))
            {
              holder[k]        = rank;
              located[k].unit  = u;
              located[k].dofs.resize(cell->get_fe().n_dofs_per_cell());
              cell->get_dof_indices(located[k].dofs);
            }
          }
    // A point on a face between ranks: the lowest rank that holds it answers.
    MPI_Allreduce(holder.data(), first.data(), int(points.size()), MPI_INT, MPI_MIN, comm);
    for (std::size_t k = 0; k < points.size(); ++k)
    {
      if (first[k] == none)
        throw InputError("point (" + std::to_string(points[k][0]) + ", " + std::to_string(points[k][1]) + ", " +
                         std::to_string(points[k][2]) + ") m lies outside the mesh");
      located[k].mine = first[k] == rank;
    }
    return located;
  }
} // namespace heart
