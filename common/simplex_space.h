#pragma once

#include "dealii_mesh.h"
#include "tet_mesh.h"

#include <deal.II/distributed/fully_distributed_tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/mapping_fe.h>
#include <deal.II/lac/petsc_vector.h>

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace heart
{
  class CheckpointWriter;
  class CheckpointReader;

  /// A case mesh distributed over a communicator: every rank keeps its METIS part of the
  /// (setup-time, serial) mesh as a fully distributed triangulation, with the P1 mapping that
  /// every function taking a mapping needs on simplices (the default MappingQ1 crashes there).
  /// One DistributedMesh can carry several SimplexSpaces (as the monodomain's potential and the
  /// displacement it receives).
  class DistributedMesh
  {
  public:
    DistributedMesh(MPI_Comm comm, const TetMesh &mesh);
    /// A generated serial triangulation (a benchmark slab), partitioned here; mesh() is empty.
    DistributedMesh(MPI_Comm comm, dealii::Triangulation<3> &serial);
    DistributedMesh(const DistributedMesh &) = delete;
    DistributedMesh &operator=(const DistributedMesh &) = delete;

    MPI_Comm                                                    comm() const { return communicator; }
    const TetMesh                                              &mesh() const { return serial; }
    const dealii::parallel::fullydistributed::Triangulation<3> &triangulation() const { return tria; }
    const dealii::MappingFE<3>                                 &mapping() const { return map; }
    /// The serial mesh's vertices of a coarse cell (its index in the serial mesh, as
    /// cell->id().get_coarse_cell_id()), in the cell's vertex order, and the serial vertex count:
    /// names of the vertices that do not depend on the partition.
    const std::array<unsigned int, 4> &cell_vertices(std::size_t coarse) const
    {
      return serial.cells.empty() ? generated_cells[coarse] : serial.cells[coarse];
    }
    std::size_t n_vertices() const { return n_serial_vertices; }
    /// The serial mesh's vertices of the locally owned cells, each once, sorted: where a rank
    /// holds vertex fields without holding one of the whole mesh.
    std::vector<unsigned int> local_vertices() const;

  private:
    MPI_Comm                                             communicator;
    TetMesh                                              serial;
    dealii::parallel::fullydistributed::Triangulation<3> tria;
    dealii::MappingFE<3>                                 map;
    std::size_t                                          n_serial_vertices = 0;
    std::vector<std::array<unsigned int, 4>>             generated_cells; ///< a generated mesh's cells
  };

  /// A Lagrange finite element space on a DistributedMesh: P_degree with `components`
  /// components (FE_SimplexP, as an FESystem), its DoFs, the owned and locally relevant index
  /// sets, and ParaView output of its vectors. For P1 every vertex's components are consecutive
  /// DoFs (the block structure PETSc's AMG and field splits use).
  class SimplexSpace
  {
  public:
    SimplexSpace(const DistributedMesh &mesh, unsigned int degree, unsigned int components);
    SimplexSpace(const SimplexSpace &) = delete;
    SimplexSpace &operator=(const SimplexSpace &) = delete;

    const DistributedMesh          &mesh() const { return distributed; }
    MPI_Comm                        comm() const { return distributed.comm(); }
    const dealii::FESystem<3>      &fe() const { return element; }
    const dealii::MappingFE<3>     &mapping() const { return distributed.mapping(); }
    const dealii::DoFHandler<3>    &dofs() const { return handler; }
    const dealii::IndexSet         &owned() const { return owned_dofs; }
    const dealii::IndexSet         &relevant() const { return relevant_dofs; }
    unsigned int                    degree() const { return element.degree; }
    dealii::types::global_dof_index n_dofs() const { return handler.n_dofs(); }
    /// For every owned DoF (in the order of owned()), an id that does not depend on the
    /// partition: from the serial mesh's vertices it lies on (a vertex, or an edge's two ends for
    /// P2) and its place among that entity's DoFs. A checkpoint stores fields by these ids, so
    /// that a run can continue on another rank count. Computed once (every step's state is
    /// held for a checkpoint at a failure).
    const std::vector<std::uint64_t> &owned_node_ids() const;
    /// An owned vector of this space into a checkpoint by owned_node_ids(), and back.
    void save(CheckpointWriter &out, const std::string &name, const dealii::PETScWrappers::MPI::Vector &v) const;
    void restore(const CheckpointReader &in, const std::string &name, dealii::PETScWrappers::MPI::Vector &v) const;

    /// A vector of owned entries, and one with the ghosts too.
    dealii::PETScWrappers::MPI::Vector owned_vector() const;
    /// The locally relevant entries of a ghosted vector of this space as a plain array, in the
    /// order of relevant() (relevant().index_within_set(dof) finds a DoF's entry): the cell
    /// loops read arrays, not PETSc's element access.
    void gather(const dealii::PETScWrappers::MPI::Vector &ghosted, std::vector<double> &out) const;
    dealii::PETScWrappers::MPI::Vector ghosted_vector() const;

    /// Owned DoFs of the given components on faces with the given boundary ids (none: empty).
    std::vector<dealii::types::global_dof_index> boundary_dofs(const std::vector<unsigned int> &ids,
                                                               const std::vector<bool>         &components) const;

    /// Calls f(cell, v, id) for each vertex v of each boundary face with an id in `ids`, on every
    /// cell this rank knows, owned or ghost: a vertex whose DoFs this rank owns may lie only on
    /// other ranks' boundary faces. A vertex on several such faces comes once per face. Returns
    /// every boundary id seen on those cells.
    std::set<unsigned int> for_each_boundary_vertex(
      const std::vector<unsigned int> &ids,
      const std::function<void(const dealii::DoFHandler<3>::active_cell_iterator &, unsigned int, unsigned int)> &f) const;

    /// A named field of the output: a ghosted vector of this space and the name of each component
    /// (equal names make a vector field in ParaView).
    using Field = std::pair<const dealii::PETScWrappers::MPI::Vector *, std::vector<std::string>>;
    /// <dir>/<name>_<index>.pvtu at simulated time `time` [s] on the reference mesh (a moving
    /// mesh writes its displacement as a field, for ParaView's Warp By Vector); returns the
    /// .pvtu file name.
    std::string write(const std::string &dir, const std::string &name, unsigned int index, double time,
                      const std::vector<Field> &fields) const;

  private:
    const DistributedMesh &distributed;
    dealii::FESystem<3>    element;
    dealii::DoFHandler<3>  handler;
    dealii::IndexSet       owned_dofs, relevant_dofs;
    std::vector<dealii::types::global_dof_index> relevant_list; ///< relevant_dofs, expanded
    mutable std::vector<std::uint64_t>           node_ids;      ///< owned_node_ids(), once computed
  };
} // namespace heart
