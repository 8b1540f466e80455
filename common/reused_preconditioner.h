#pragma once

#include <deal.II/lac/petsc_vector.h>

#include <petscksp.h>

#include <functional>
#include <string>

namespace heart
{
  /// GMRES (restart 200) on `matrix`, preconditioned from the right so that its tolerance is
  /// on the true residual; its PETSc options carry `prefix`. The caller sets the
  /// preconditioner and destroys the KSP.
  KSP right_preconditioned_gmres(MPI_Comm comm, const std::string &prefix, Mat matrix);

  /// Solves with a KSP whose preconditioner is kept across solves while it serves: it is
  /// rebuilt when asked, when a reused one fails (then the solve is repeated), and when the
  /// last solve needed more than twice (plus 5) the iterations of the first solve after the
  /// last rebuild (a reuse that has gone stale). For the systems whose matrix changes a little
  /// from step to step (the fluid, the monolithic FSI).
  ///
  /// Every build is made on a new KSP. Rebuilt in place, the block preconditioner of the left
  /// heart's FSI got worse with the run's history: at t = 0.1 s a rebuild needed 220 GMRES
  /// iterations per step where new objects on the same matrix need 102, and at 0.12 s a
  /// rebuild did not converge in 1 000 (docs/fsi.md).
  class ReusedPreconditioner
  {
  public:
    /// `what` names the solver in the error of a solve that does not converge. `create`
    /// makes the KSP on the system's matrix, with its preconditioner chosen; it may set it up.
    ReusedPreconditioner(const std::string &what, std::function<KSP()> create);
    ~ReusedPreconditioner();
    ReusedPreconditioner(const ReusedPreconditioner &) = delete;
    ReusedPreconditioner &operator=(const ReusedPreconditioner &) = delete;

    /// Solves with the operator `op` (the matrix, or a LowRankOperator's shell around it),
    /// preconditioned from `matrix`. A solve that still fails throws a RunError with the
    /// reason, the iterations and the residual. Returns the iterations.
    unsigned int solve(Mat op, Mat matrix, const dealii::PETScWrappers::MPI::Vector &b,
                       dealii::PETScWrappers::MPI::Vector &x, double relative_tolerance, bool rebuild);
    unsigned int setups() const { return n_setups; }

  private:
    std::string           what;
    std::function<KSP()>  create;
    KSP                   ksp              = nullptr;
    unsigned int n_setups         = 0;
    unsigned int fresh_iterations = 0; ///< of the first solve after the last rebuild
    bool         stale            = false;
  };
} // namespace heart
