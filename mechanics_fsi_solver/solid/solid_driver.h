#pragma once

#include "block_linear_solver.h"
#include "cell_matrix.h"
#include "newton_solver.h"
#include "solid_mechanics.h"
#include "timers.h"

#include <functional>
#include <string>
#include <vector>

namespace heart::mechanics
{
  /// mechanics_fsi_solver with the solid block alone: it owns the block's system (the tangent,
  /// the linear solver), Newton, the load ramp and the time steps; SolidMechanics assembles
  /// into them.
  class SolidDriver
  {
  public:
    SolidDriver(MPI_Comm comm, SolidMechanics &solid, const SolidParameters &parameters, Timers &timers);

    /// Ramps the loads (pressures, active tension) from 0 to their full values in load steps;
    /// a load step whose Newton iteration fails is halved (at most Max step halvings times),
    /// which is logged through `report`. Returns one record per accepted step.
    /// `progress` (if given) gets the load factor after every accepted step.
    std::vector<NewtonRecord> ramp(const std::function<void(const std::string &)> &report,
                                   const std::function<void(double)>             &progress = {});

    /// Elastodynamics from the ramp's equilibrium, steps of dt (SolidMechanics::start_time_stepping).
    void start_time_stepping(double dt);
    /// Solves d^{n+1} under the current loads. It may be called again in the same step (a new
    /// cavity pressure); accept_step() then ends the step. A Newton iteration that does not
    /// converge is an error naming the step. `predicted`: a re-solve whose start the caller
    /// moved to first order in the load change, so that its first residual may already meet the
    /// tolerance (no Newton iteration).
    NewtonRecord solve_step(bool predicted = false);
    /// The sensitivity ∂d/∂p = -K^-1 ∂R/∂p of the last solve to the pressure on boundary `id`,
    /// with the step's tangent and preconditioner (SolidMechanics::pressure_derivative).
    dealii::PETScWrappers::MPI::Vector pressure_sensitivity(unsigned int id);
    void         accept_step();
    /// Steps whose extrapolated first guess failed (solve_step), in this run.
    unsigned long rejected_guesses() const { return rejected; }
    /// The time-stepping state into a checkpoint. The next solve refactors the LU, as the
    /// first solve of a run restarted there does, so that both go on alike.
    void save(CheckpointWriter &out);
    /// Continues time stepping of steps dt from a checkpoint instead of the ramp's equilibrium.
    void restore(const CheckpointReader &in, double dt);

  private:
    /// Newton at the block's current load; false (and d restored) if it does not converge.
    bool attempt(NewtonRecord &record, bool in_step, bool predicted = false);
    /// Why the last Newton attempt failed (and forgets it).
    std::string why_failed();
    /// A load step grows to at most this many nominal steps (1 / Load steps).
    static constexpr double growth_limit = 2;

    SolidMechanics   &solid;
    SolidParameters   p;
    Timers           &timers;
    CellMatrix        tangent;
    BlockLinearSolver linear;
    NewtonSolver      newton;
    std::string       failure;            ///< why the last Newton attempt failed
    long              steps_taken    = 0;
    double            step_reference = 0; ///< the time step's largest first residual
    unsigned long     rejected       = 0;
    /// Newton iterations of the last time step's first solve: the next one is expected to need
    /// as many, so its checks before that carry the tangent (NewtonStart).
    unsigned int      first_solve_iterations = 1;
  };
} // namespace heart::mechanics
