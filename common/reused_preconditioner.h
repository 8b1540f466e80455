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
  class ReusedPreconditioner
  {
  public:
    /// `what` names the solver in the error of a solve that does not converge.
    explicit ReusedPreconditioner(const std::string &what) : what(what) {}
    /// A solve that still fails throws a RunError with the reason, the iterations and the
    /// residual. `before_setup` (if any) runs before every build, told whether it is the
    /// first; it may replace `ksp` by a new one with the same operators. Returns the
    /// iterations.
    unsigned int solve(KSP &ksp, Mat matrix, const dealii::PETScWrappers::MPI::Vector &b,
                       dealii::PETScWrappers::MPI::Vector &x, double relative_tolerance, bool rebuild,
                       const std::function<void(bool first)> &before_setup = {});
    unsigned int setups() const { return n_setups; }

  private:
    std::string  what;
    unsigned int n_setups         = 0;
    unsigned int fresh_iterations = 0; ///< of the first solve after the last rebuild
    bool         stale            = false;
  };
} // namespace heart
