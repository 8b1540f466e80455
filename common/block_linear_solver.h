#pragma once

#include <deal.II/base/index_set.h>
#include <deal.II/base/point.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/petsc_vector.h>

#include "cell_matrix.h"
#include "low_rank_operator.h"
#include "newton_solver.h"

#include <petscksp.h>

#include <string>
#include <vector>

namespace heart
{
  /// The linear systems of a displacement field (the solid, the ALE lifting): a CellMatrix with
  /// block size 3 (the driver's), solved by GMRES (CG for a symmetric positive definite matrix)
  /// with smoothed aggregation AMG (PETSc GAMG) that knows the six rigid-body modes, built from
  /// the node coordinates, or by FGMRES with a sparse direct solver's LU. deal.II 9.4's PETSc wrappers cannot set
  /// a near-null space, hence the direct PETSc calls.
  class BlockLinearSolver : public LinearSolver
  {
  public:
    /// amg: GMRES + GAMG with rigid-body modes (large meshes). direct: a parallel sparse LU
    /// (MUMPS), refactored at every solve (small benchmark meshes, nearly incompressible P2,
    /// where GAMG needs hundreds of iterations).
    enum class Method
    {
      amg,
      cg_amg, ///< CG + GAMG: symmetric positive definite matrices (the harmonic lifting)
      direct
    };
    /// `owner` names the field in error messages ("mechanics", "ale").
    BlockLinearSolver(MPI_Comm comm, const CellMatrix &matrix, const std::vector<dealii::Point<3>> &owned_node_coordinates,
                      Method method, const std::string &owner);
    ~BlockLinearSolver();
    BlockLinearSolver(const BlockLinearSolver &) = delete;
    BlockLinearSolver &operator=(const BlockLinearSolver &) = delete;

    /// From now on the operator is the matrix plus `term` (when active): GMRES solves with it,
    /// preconditioned by the LU or AMG of the matrix alone (LowRankOperator).
    void add_low_rank(const LowRankTerm &term) { op.add(term); }

    /// Solves A x = b to the relative tolerance. The AMG hierarchy is rebuilt when asked
    /// (and whenever a reused one fails to converge); a solve that still fails throws.
    /// Returns the GMRES iterations.
    unsigned int solve(const dealii::PETScWrappers::MPI::Vector &b, dealii::PETScWrappers::MPI::Vector &x,
                       double relative_tolerance, bool rebuild_preconditioner) override;

    unsigned int n_preconditioner_setups() const override { return setups; }
    /// direct only: keep the LU of an earlier matrix as GMRES's preconditioner until a solve
    /// needs more than 20 iterations (then the next solve refactors), instead of refactoring
    /// at every solve. Pays in time steps, where the tangent changes little.
    /// The next solve refactors either way: the LU at hand is of another kind of matrix (the
    /// quasi-static tangent of a ramp needed 75 GMRES iterations in the first time step).
    void reuse_factorisation(bool reuse)
    {
      reuse_lu = reuse;
      stale    = true;
    }

  private:
    const CellMatrix   &matrix;
    LowRankOperator     op;
    KSP                 ksp = nullptr;
    std::vector<double> coordinates;
    unsigned int        setups = 0;
    Method              method;
    bool                reuse_lu = false, stale = false;
    std::string         owner;
  };
} // namespace heart
