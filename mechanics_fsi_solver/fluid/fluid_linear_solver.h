#pragma once

#include "cell_matrix.h"
#include "newton_solver.h"
#include "low_rank_operator.h"
#include "reused_preconditioner.h"

#include <deal.II/lac/petsc_vector.h>

#include <petscksp.h>

#include <string>

namespace heart::mechanics
{
  /// The velocity–pressure systems of the fluid: right-preconditioned GMRES with a block
  /// lower-triangular Schur-complement preconditioner (PETSc PCFIELDSPLIT on the node blocks
  /// (u_x, u_y, u_z | p)), the block-triangular preconditioner the reference paper uses
  /// (Bucelli et al. 2022) with the SIMPLE approximation of the Schur complement,
  /// S = C + B diag(F)^-1 Bᵀ (the system is [F -Bᵀ; B C], C the PSPG pressure block), by BoomerAMG (HMIS coarsening, ext+i
  /// interpolation, one level of aggressive coarsening); the velocity block F by block-Jacobi
  /// ILU(0) (the mass-dominated F of cardiac time steps) or BoomerAMG (large steps, steady
  /// flow). docs/fluid.md gives the measured iteration counts and times.
  /// PETSC_OPTIONS with the prefix -fluid_ can still change every choice.
  class FluidLinearSolver : public LinearSolver
  {
  public:
    enum class VelocityPreconditioner
    {
      ilu,
      amg
    };
    FluidLinearSolver(MPI_Comm comm, const CellMatrix &matrix, VelocityPreconditioner velocity);

    /// Solves A x = b to the relative tolerance, the preconditioner kept while it serves
    /// (ReusedPreconditioner). Returns the GMRES iterations.
    unsigned int solve(const dealii::PETScWrappers::MPI::Vector &b, dealii::PETScWrappers::MPI::Vector &x,
                       double relative_tolerance, bool rebuild_preconditioner) override;
    unsigned int n_preconditioner_setups() const override { return reuse.setups(); }
    /// From now on the operator is the matrix plus `term` (when active), preconditioned as the
    /// matrix alone (LowRankOperator): the sections' 0D impedance (FluidDynamics).
    void add_low_rank(const LowRankTerm &term) { op.add(term); }

  private:
    const CellMatrix    &matrix;
    LowRankOperator      op;
    ReusedPreconditioner reuse;
  };

  /// The fluid's block preconditioner (above) on `pc`, whose options carry `prefix` ("fluid_"
  /// for the fluid alone; the monolithic FSI's fluid split has its own): set up from the
  /// node blocks of its matrix, so it works on the fluid block of a larger system too.
  void set_up_fluid_preconditioner(PC pc, const std::string &prefix, FluidLinearSolver::VelocityPreconditioner velocity);
} // namespace heart::mechanics
