#pragma once

#include "cell_matrix.h"
#include "simplex_space.h"

#include <deal.II/base/index_set.h>
#include <deal.II/lac/petsc_vector.h>

#include <petscmat.h>

#include <map>
#include <unordered_map>
#include <utility>
#include <vector>

namespace heart::mechanics
{
  /// Σ between the fluid and the solid meshes, and the numbering of the monolithic FSI system.
  ///
  /// The meshes conform at Σ: every fluid vertex on Σ has a solid twin at the same place. The
  /// kinematic condition u = (d - d^n) / Δt on Σ is imposed by condensation (reference paper
  /// sec. 3.2): the fluid's velocity DoFs on Σ are not unknowns of the system; the solid's
  /// displacement DoFs are, and each fluid row of an interface velocity is added to its twin's
  /// solid row. That sum is the dynamic condition σ_f n = σ_s n in weak form (one test function
  /// on both sides), with the fluid's force as its residual gives it. The solid keeps the
  /// interface unknowns because its displacement is the state both the kinematic condition
  /// and ale_solver's lifting need, and a clamped solid DoF then fixes its fluid twin too.
  ///
  /// The system's rows: rank r owns its fluid DoFs, then its solid DoFs, so that each block
  /// is a contiguous range on every rank (PETSc's field splits). The condensed fluid rows stay
  /// in the system as identity rows, to keep the fluid's four DoFs per node.
  class FsiInterface
  {
  public:
    /// `fluid_cell_dofs` and `solid_cell_dofs` are the blocks' cell DoF lists (their
    /// CellMatrix patterns), `solid_fixed` the solid's clamped owned DoFs. A fluid vertex on
    /// the boundary `sigma` without a solid twin is an InputError (the meshes do not conform).
    FsiInterface(const SimplexSpace &fluid, const std::vector<dealii::types::global_dof_index> &fluid_cell_dofs,
                 const SimplexSpace &solid, const std::vector<dealii::types::global_dof_index> &solid_cell_dofs,
                 const std::vector<PetscInt> &solid_fixed, unsigned int sigma, double dt);
    ~FsiInterface();
    FsiInterface(const FsiInterface &) = delete;
    FsiInterface &operator=(const FsiInterface &) = delete;

    const dealii::IndexSet &owned() const { return owned_rows; }
    const BlockPlacement   &fluid_placement() const { return fluid_place; }
    const BlockPlacement   &solid_placement() const { return solid_place; }
    /// The 1 x 1 "cells" of the condensed fluid rows (their diagonal), segment 2 of the matrix.
    const std::vector<dealii::types::global_dof_index> &condensed_rows() const { return condensed_system; }
    /// The system's Dirichlet rows: the blocks' own (in the system's numbering) and the condensed ones.
    std::vector<PetscInt> fixed_rows(const std::vector<PetscInt> &fluid_dirichlet,
                                     const std::vector<PetscInt> &solid_fixed) const;

    /// The fluid's owned velocity DoFs on Σ that are condensed (their twin is not clamped).
    const std::vector<PetscInt> &condensed_fluid_dofs() const { return condensed_fluid; }
    /// The solid displacement at the fluid's owned Σ velocity DoFs (a fluid-layout vector, zero
    /// elsewhere): x = T d, with T the twin injection.
    void to_fluid(const dealii::PETScWrappers::MPI::Vector &d, dealii::PETScWrappers::MPI::Vector &x) const;
    /// The entries of a fluid-layout vector at the condensed DoFs.
    std::vector<double> at_condensed(const dealii::PETScWrappers::MPI::Vector &x) const;

    /// Copies the fluid and solid parts of a system vector into the blocks' owned vectors.
    void split(const dealii::PETScWrappers::MPI::Vector &system, dealii::PETScWrappers::MPI::Vector &fluid_part,
               dealii::PETScWrappers::MPI::Vector &solid_part) const;
    /// The system's fluid and solid rows this rank owns: [first, first + fluid) and the next `solid`.
    PetscInt first_row() const { return first; }
    PetscInt n_fluid_rows() const { return n_fluid; }
    PetscInt n_solid_rows() const { return n_solid; }
    /// Interface vertices (twins) on all ranks.
    std::size_t n_interface_vertices() const { return n_twins; }

  private:
    /// A twin's first displacement DoF (solid numbering) and whether it is clamped, by solid vertex.
    using TwinDofs = std::unordered_map<unsigned int, std::pair<PetscInt, bool>>;
    /// The blocks' row ranges on every rank, and this rank's rows.
    void number_rows(const SimplexSpace &fluid, const SimplexSpace &solid);
    static std::size_t              owner(const std::vector<PetscInt> &start, PetscInt g);
    dealii::types::global_dof_index fluid_row(PetscInt g) const;
    dealii::types::global_dof_index solid_row(PetscInt g) const;
    static TwinDofs twin_dofs(const SimplexSpace &solid, const std::unordered_map<unsigned int, unsigned int> &twin_of,
                              const std::vector<PetscInt> &solid_fixed);
    /// The fluid's placement and its condensed DoFs; returns the owned Σ velocity DoFs' twins.
    std::map<PetscInt, PetscInt> place_fluid_cells(const SimplexSpace                                  &fluid,
                                                   const std::vector<dealii::types::global_dof_index> &cell_dofs,
                                                   const std::unordered_map<unsigned int, unsigned int> &twin_of,
                                                   const TwinDofs &solid_dof, double dt);

    PetscInt                                     first = 0, n_fluid = 0, n_solid = 0;
    dealii::IndexSet                             owned_rows;
    BlockPlacement                               fluid_place, solid_place;
    std::vector<dealii::types::global_dof_index> condensed_system;
    std::vector<PetscInt>                        condensed_fluid;
    /// The system row of each fluid and solid DoF: the owner's first row plus the offset.
    std::vector<PetscInt> fluid_start, solid_start, row_start, fluid_count;
    Mat                   twin = nullptr; ///< T: fluid rows, solid columns
    std::size_t           n_twins = 0;
    std::size_t           my_rank = 0;
  };
} // namespace heart::mechanics
