#include "simplex_space.h"
#include "checkpoint.h"
#include "errors.h"
#include "field_series.h"

#include <algorithm>

#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_simplex_p.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/tria_description.h>
#include <deal.II/numerics/data_out.h>

#include <limits>
#include <set>

namespace heart
{
  DistributedMesh::DistributedMesh(MPI_Comm comm, const TetMesh &mesh)
    : communicator(comm)
    , serial(mesh)
    , tria(comm)
    , map(dealii::FE_SimplexP<3>(1))
    , n_serial_vertices(mesh.points.size())
  {
    build_distributed(serial, tria);
  }

  DistributedMesh::DistributedMesh(MPI_Comm comm, dealii::Triangulation<3> &generated)
    : communicator(comm)
    , tria(comm)
    , map(dealii::FE_SimplexP<3>(1))
    , n_serial_vertices(generated.n_vertices())
  {
    for (const auto &cell : generated.active_cell_iterators())
    {
      std::array<unsigned int, 4> v;
      for (unsigned int k = 0; k < 4; ++k)
        v[k] = cell->vertex_index(k);
      generated_cells.push_back(v);
    }
    dealii::GridTools::partition_triangulation(dealii::Utilities::MPI::n_mpi_processes(comm), generated);
    tria.create_triangulation(
      dealii::TriangulationDescription::Utilities::create_description_from_triangulation(generated, comm));
  }

  std::vector<unsigned int> DistributedMesh::local_vertices() const
  {
    std::vector<unsigned int> vertices;
    for (const auto &cell : tria.active_cell_iterators())
      if (cell->is_locally_owned())
        for (const unsigned int v : cell_vertices(cell->id().get_coarse_cell_id()))
          vertices.push_back(v);
    std::sort(vertices.begin(), vertices.end());
    vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
    return vertices;
  }

  SimplexSpace::SimplexSpace(const DistributedMesh &mesh, unsigned int degree, unsigned int components)
    : distributed(mesh)
    , element(dealii::FE_SimplexP<3>(degree), components)
  {
    handler.reinit(mesh.triangulation());
    handler.distribute_dofs(element);
    owned_dofs = handler.locally_owned_dofs();
    dealii::DoFTools::extract_locally_relevant_dofs(handler, relevant_dofs);
    relevant_list.assign(relevant_dofs.begin(), relevant_dofs.end());
  }

  dealii::PETScWrappers::MPI::Vector SimplexSpace::owned_vector() const
  {
    return dealii::PETScWrappers::MPI::Vector(owned_dofs, comm());
  }

  dealii::PETScWrappers::MPI::Vector SimplexSpace::ghosted_vector() const
  {
    return dealii::PETScWrappers::MPI::Vector(owned_dofs, relevant_dofs, comm());
  }

  namespace
  {
    /// Which of the cell's vertices has the triangulation's vertex index `index`.
    unsigned int cell_vertex(const dealii::DoFHandler<3>::active_cell_iterator &cell, unsigned int index)
    {
      for (unsigned int v = 0; v < cell->n_vertices(); ++v)
        if (cell->vertex_index(v) == index)
          return v;
      throw RunError("cell_vertex: a line's vertex is not one of its cell's");
    }
  } // namespace

  const std::vector<std::uint64_t> &SimplexSpace::owned_node_ids() const
  {
    if (!node_ids.empty() || owned_dofs.n_elements() == 0)
      return node_ids;
    if (element.degree > 2)
      throw RunError("SimplexSpace::owned_node_ids: P" + std::to_string(element.degree) +
                     " has DoFs inside faces; only P1 and P2 are named");
    const std::uint64_t n = distributed.n_vertices(), none = std::numeric_limits<std::uint64_t>::max();
    const unsigned int per_vertex = element.n_dofs_per_vertex(), per_line = element.n_dofs_per_line();
    std::vector<std::uint64_t>                   ids(owned_dofs.n_elements(), none);
    std::vector<dealii::types::global_dof_index> local(element.n_dofs_per_cell());
    // Local DoFs come vertex by vertex, then line by line (deal.II's order); an owned DoF lies
    // on an owned cell.
    for (const auto &cell : handler.active_cell_iterators())
    {
      if (!cell->is_locally_owned())
        continue;
      cell->get_dof_indices(local);
      const auto &vertices = distributed.cell_vertices(cell->id().get_coarse_cell_id());
      for (unsigned int i = 0; i < local.size(); ++i)
      {
        if (!owned_dofs.is_element(local[i]))
          continue;
        std::uint64_t a, b, within;
        if (i < 4 * per_vertex)
          a = b = vertices[i / per_vertex], within = i % per_vertex;
        else
        {
          const unsigned int line = (i - 4 * per_vertex) / per_line;
          within                  = (i - 4 * per_vertex) % per_line;
          a = vertices[cell_vertex(cell, cell->line(line)->vertex_index(0))];
          b = vertices[cell_vertex(cell, cell->line(line)->vertex_index(1))];
          if (a > b)
            std::swap(a, b);
        }
        ids[owned_dofs.index_within_set(local[i])] = (a * n + b) * std::max(per_vertex, per_line) + within;
      }
    }
    if (std::count(ids.begin(), ids.end(), none) > 0)
      throw RunError("SimplexSpace::owned_node_ids: an owned DoF lies on no owned cell");
    node_ids = std::move(ids);
    return node_ids;
  }

  void SimplexSpace::save(CheckpointWriter &out, const std::string &name,
                          const dealii::PETScWrappers::MPI::Vector &v) const
  {
    // A PETSc vector's local array holds its owned entries in the order of owned() (one
    // contiguous range): copied at once, as every step's state is held.
    const PetscScalar *entries;
    if (VecGetArrayRead(static_cast<const Vec &>(v), &entries) != 0)
      throw RunError("checkpoint: cannot read the vector '" + name + "'");
    const std::vector<double> values(entries, entries + owned_dofs.n_elements());
    VecRestoreArrayRead(static_cast<const Vec &>(v), &entries);
    out.add_field(name, owned_node_ids(), values, 1);
  }

  void SimplexSpace::restore(const CheckpointReader &in, const std::string &name,
                             dealii::PETScWrappers::MPI::Vector &v) const
  {
    const std::vector<double> values = in.get_field(name, owned_node_ids(), 1);
    for (std::size_t i = 0; i < values.size(); ++i)
      v(owned_dofs.nth_index_in_set(i)) = values[i];
    v.compress(dealii::VectorOperation::insert);
  }

  void SimplexSpace::gather(const dealii::PETScWrappers::MPI::Vector &ghosted, std::vector<double> &out) const
  {
    out.resize(relevant_list.size());
    ghosted.extract_subvector_to(relevant_list.begin(), relevant_list.end(), out.begin());
  }

  std::set<unsigned int> SimplexSpace::for_each_boundary_vertex(
    const std::vector<unsigned int> &ids,
    const std::function<void(const dealii::DoFHandler<3>::active_cell_iterator &, unsigned int, unsigned int)> &f) const
  {
    std::set<unsigned int> found;
    for (const auto &cell : handler.active_cell_iterators())
    {
      if (cell->is_artificial())
        continue;
      for (const unsigned int face : cell->face_indices())
      {
        if (!cell->face(face)->at_boundary())
          continue;
        const unsigned int id = cell->face(face)->boundary_id();
        found.insert(id);
        if (!std::count(ids.begin(), ids.end(), id))
          continue;
        for (unsigned int v = 0; v < cell->n_vertices(); ++v)
          for (unsigned int w = 0; w < cell->face(face)->n_vertices(); ++w)
            if (cell->vertex_index(v) == cell->face(face)->vertex_index(w))
              f(cell, v, id);
      }
    }
    return found;
  }

  std::vector<dealii::types::global_dof_index> SimplexSpace::boundary_dofs(const std::vector<unsigned int> &ids,
                                                                           const std::vector<bool> &components) const
  {
    std::vector<dealii::types::global_dof_index> out;
    // An empty id set would mean every boundary to deal.II.
    if (ids.empty())
      return out;
    const std::set<dealii::types::boundary_id> set(ids.begin(), ids.end());
    for (const auto dof : dealii::DoFTools::extract_boundary_dofs(handler, dealii::ComponentMask(components), set))
      if (owned_dofs.is_element(dof))
        out.push_back(dof);
    return out;
  }

  std::string SimplexSpace::write(const std::string &dir, const std::string &name, unsigned int index, double time,
                                  const std::vector<Field> &fields) const
  {
    dealii::DataOut<3> out;
    out.attach_dof_handler(handler);
    for (const auto &[vector, names] : fields)
    {
      std::vector<dealii::DataComponentInterpretation::DataComponentInterpretation> kind;
      for (std::size_t c = 0; c < names.size(); ++c)
      {
        const bool paired = (c > 0 && names[c - 1] == names[c]) || (c + 1 < names.size() && names[c + 1] == names[c]);
        kind.push_back(paired ? dealii::DataComponentInterpretation::component_is_part_of_vector
                              : dealii::DataComponentInterpretation::component_is_scalar);
      }
      out.add_data_vector(*vector, names, dealii::DataOut<3>::type_dof_data, kind);
    }
    out.build_patches(mapping(), element.degree);
    out.set_flags(dealii::DataOutBase::VtkFlags(time, index, true, dealii::DataOutBase::VtkFlags::best_speed));
    return write_pvtu(out, dir, name, index, comm());
  }
} // namespace heart
