#pragma once

#include "cell_matrix.h"
#include "fluid_linear_solver.h"
#include "fsi_interface.h"
#include "newton_solver.h"
#include "low_rank_operator.h"
#include "reused_preconditioner.h"

#include <deal.II/base/point.h>

#include <petscksp.h>

#include <string>
#include <vector>

namespace heart::mechanics
{
  /// The linear systems of the monolithic FSI: right-preconditioned deflated GMRES with a block
  /// preconditioner on the fluid and solid blocks (PETSc PCFIELDSPLIT on the system's two row
  /// ranges). The fluid block gets the fluid's own preconditioner (FluidLinearSolver: SIMPLE
  /// Schur complement, BoomerAMG on the pressure), the solid block smoothed aggregation AMG
  /// with the rigid-body modes. The blocks are combined as
  /// - lower triangular: fluid, then solid with the fluid's traction on Σ (the reference
  ///   paper's choice, after Bucelli et al. 2022);
  /// - solid first: solid, then fluid with the wall's velocity (the other triangle; the
  ///   default: the left heart with its valves closed needs a third of the iterations);
  /// - symmetric: block symmetric Gauss–Seidel (both triangles, two fluid applications);
  /// - diagonal: block Jacobi, no coupling (the baseline the others improve on).
  /// PETSC_OPTIONS with the prefix -fsi_ can still change every choice.
  class FsiLinearSolver : public LinearSolver
  {
  public:
    enum class Coupling
    {
      lower_triangular,
      solid_first,
      symmetric,
      diagonal
    };
    static Coupling parse(const std::string &name);

    FsiLinearSolver(MPI_Comm comm, const CellMatrix &matrix, const FsiInterface &sigma,
                    const std::vector<dealii::Point<3>> &solid_nodes, Coupling coupling,
                    FluidLinearSolver::VelocityPreconditioner velocity);
    ~FsiLinearSolver();
    FsiLinearSolver(const FsiLinearSolver &) = delete;
    FsiLinearSolver &operator=(const FsiLinearSolver &) = delete;

    /// Solves A x = b to the relative tolerance, the preconditioner kept while it serves
    /// (ReusedPreconditioner). Returns the GMRES iterations.
    unsigned int solve(const dealii::PETScWrappers::MPI::Vector &b, dealii::PETScWrappers::MPI::Vector &x,
                       double relative_tolerance, bool rebuild_preconditioner) override;
    unsigned int n_preconditioner_setups() const override { return reuse.setups(); }
    /// From now on the operator is the matrix plus `term` (when active), preconditioned as the
    /// matrix alone (LowRankOperator): the sections' 0D impedance (FluidDynamics).
    void add_low_rank(const LowRankTerm &term) { op.add(term); }

  private:
    /// GMRES and the block preconditioner on the system's matrix, set up on it.
    KSP create_krylov_solver(MPI_Comm comm);

    const CellMatrix   &matrix;
    const Coupling      coupling;
    const FluidLinearSolver::VelocityPreconditioner velocity;
    IS                  fluid_rows = nullptr, solid_rows = nullptr;
    PC                  solid_pc = nullptr;
    std::vector<double>  coordinates;
    LowRankOperator      op;
    ReusedPreconditioner reuse;
  };
} // namespace heart::mechanics
