#pragma once

#include "cell_matrix.h"
#include "timers.h"

#include <deal.II/lac/petsc_vector.h>

#include <functional>
#include <string>
#include <vector>

namespace heart
{
  /// A field block as Newton sees it: the solid, the fluid, and (later) both in one system.
  /// The block holds its state and constraints and assembles into a system it is handed.
  class NonlinearBlock
  {
  public:
    virtual ~NonlinearBlock() = default;
    /// The residual (and, with a matrix, the Jacobian) at the current iterate; the rows of
    /// constrained DoFs are zero (in the matrix, CellMatrix::finish). Returns |R|. An inverted
    /// element or a non-finite value throws a RunError naming where.
    virtual double assemble(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian) = 0;
    /// x += δ.
    virtual void   update(const dealii::PETScWrappers::MPI::Vector &increment) = 0;
    virtual double solution_norm() const = 0;
    /// The round-off of the last assembled |R|: the unit round-off times the norm of the rows'
    /// sums of the magnitudes of their cell contributions (0: the block does not say). A
    /// residual near it is noise, which no Newton step reduces.
    virtual double residual_round_off() const { return 0; }
  };

  /// The linear solver of a block's system (its preconditioner knows the block's structure).
  class LinearSolver
  {
  public:
    virtual ~LinearSolver() = default;
    /// Solves A x = b to the relative tolerance, rebuilding the preconditioner when asked; a
    /// solve that does not converge throws. Returns the iterations.
    virtual unsigned int solve(const dealii::PETScWrappers::MPI::Vector &b, dealii::PETScWrappers::MPI::Vector &x,
                               double relative_tolerance, bool rebuild_preconditioner) = 0;
    virtual unsigned int n_preconditioner_setups() const = 0;
  };

  /// Newton's history of one solve.
  struct NewtonRecord
  {
    double                    load = 1; ///< the load factor (ramps)
    std::vector<double>       residuals;          ///< |R| before each iteration and at the end
    std::vector<unsigned int> linear_iterations;
    bool                      converged = false;
    /// Converged because |R| reached the block's round-off floor (NewtonSettings), not the
    /// tolerance.
    bool                      at_round_off = false;
    double                    round_off    = 0; ///< the block's residual round-off at the last check

    unsigned int iterations() const { return unsigned(linear_iterations.size()); }
    /// "|R| r0 r1 ... , GMRES k0 k1 ..." (and the round-off of |R|, if known) for the log and
    /// error messages.
    std::string history() const;
  };

  struct NewtonSettings
  {
    unsigned int max_iterations      = 25;
    double       tolerance           = 1e-9;  ///< on |R|, relative to the reference residual
    /// Or converged when the last increment is below this fraction of |x|: a residual that
    /// starts at round-off cannot shrink by the relative tolerance.
    double       increment_tolerance = 1e-10;
    double       linear_tolerance    = 1e-8;
    /// Or converged when |R| is below this multiple of the block's residual round-off
    /// (NonlinearBlock::residual_round_off): a small step's tolerance relative to its own small
    /// first residual can lie below what the residual can be computed to.
    double       round_off_factor    = 0;
    /// The problem is linear (the semi-implicit fluid): one solve, no check after it.
    bool         linear              = false;
    /// Assemble the Jacobian with every residual, or only once the residual shows another
    /// iteration is needed, so that the check after the last solve skips a Jacobian (the fluid;
    /// the solid, whose residual costs 0.53 of residual and tangent, and whose cavity
    /// iterations end every solve with such a check).
    bool         jacobian_with_residual = true;
    /// A trial state the block rejects (an inverted element, a non-finite residual) is pulled
    /// back to half of its increment, at most this many times per iteration (0: the error
    /// propagates at once, as the solid's load-step halving wants).
    unsigned int backtracking        = 0;
    std::string  timer               = "linear solve";
  };

  /// What a caller expects of one Newton solve, so that a block whose settings assemble the
  /// residual alone (NewtonSettings::jacobian_with_residual false) assembles it with the
  /// Jacobian where that Jacobian will be needed. The iterates are the same either way; the
  /// last Jacobian assembled (which a later solve with it uses) can be a later iterate's.
  struct NewtonStart
  {
    /// Solve once even when the first residual meets the tolerance (a re-solve whose reference
    /// residual is an earlier, larger one must still follow its new load). Without it, a first
    /// residual that meets the tolerance ends the solve with no Jacobian assembled (a state
    /// predicted to first order).
    bool         at_least_one_solve  = true;
    /// The iterations this solve is expected to need (those of the same solve in the last time
    /// step): the checks before the last one expected assemble the Jacobian with the residual.
    unsigned int expected_iterations = 1;
  };

  /// Newton's method on one block's system: the driver owns the matrix, the vectors and the
  /// linear solver; the block assembles into them.
  class NewtonSolver
  {
  public:
    NewtonSolver(NonlinearBlock &block, CellMatrix &jacobian, LinearSolver &linear,
                 const dealii::PETScWrappers::MPI::Vector &layout, const NewtonSettings &settings, Timers &timers);

    /// Iterates from the block's current state until |R| <= tolerance * max(reference, |R_0|);
    /// `reference` is updated (a time step's cavity iterations keep it across solves).
    /// `rebuild(it)` says whether solve `it` rebuilds the preconditioner. `start` says what the
    /// caller expects of this solve (NewtonStart). A RunError of the block or the linear solver
    /// propagates; no convergence is a record with converged false (the caller reduces the step
    /// or stops, naming it).
    NewtonRecord solve(double &reference, const std::function<bool(unsigned int)> &rebuild,
                       const NewtonStart &start = {});

    const NewtonSettings &settings() const { return s; }

  private:
    /// The block's residual (and Jacobian) at the iterate, with backtracking (settings).
    double assemble_or_backtrack(unsigned int it, bool with_jacobian);

    NonlinearBlock                    &block;
    CellMatrix                        &jacobian;
    LinearSolver                      &linear;
    NewtonSettings                     s;
    Timers                            &timers;
    dealii::PETScWrappers::MPI::Vector residual, increment;
  };
} // namespace heart
