#include "solid_driver.h"

#include "checkpoint.h"

#include "errors.h"

#include <algorithm>
#include <sstream>

namespace heart::mechanics
{
  namespace
  {
    NewtonSettings settings(const SolidParameters &p)
    {
      NewtonSettings s;
      s.max_iterations      = p.max_newton_iterations;
      s.tolerance           = p.newton_tolerance;
      s.increment_tolerance = p.increment_tolerance;
      s.linear_tolerance    = p.linear_tolerance;
      s.jacobian_with_residual = false; // the check after the last solve needs no tangent
      return s;
    }
  } // namespace

  SolidDriver::SolidDriver(MPI_Comm comm, SolidMechanics &solid, const SolidParameters &parameters, Timers &timers)
    : solid(solid)
    , p(parameters)
    , timers(timers)
    , tangent(comm, solid.state().locally_owned_elements(), solid.cell_dofs(), solid.dofs_per_cell(), 3)
    , linear(comm, tangent, solid.owned_nodes(), parameters.linear_solver, "mechanics")
    , newton(solid, tangent, linear, solid.owned_vector(), settings(parameters), timers)
  {
    linear.add_low_rank(solid.tangent_low_rank());
  }

  bool SolidDriver::attempt(NewtonRecord &record, bool in_step, bool predicted)
  {
    const dealii::PETScWrappers::MPI::Vector start = solid.state();
    // In a time step the cavity iterations re-solve d^{n+1} for pressures ever closer to each
    // other: their first residuals shrink with the pressure change. The tolerance is relative
    // to the step's largest first residual, not to each one (which would ask for round-off),
    // and each solve makes at least one iteration, so that V(p) follows every new p, unless
    // its start was predicted for the new p to first order. A new load
    // step or time step refreshes the preconditioner; the cavity iterations within a time step
    // keep it (their tangents differ only by the pressure change).
    const bool first_of_step = step_reference == 0;
    double     reference     = in_step ? step_reference : 0.0;
    try
    {
      const double load = record.load;
      NewtonStart start;
      start.at_least_one_solve  = !predicted;
      start.expected_iterations = in_step && first_of_step ? std::max(1u, first_solve_iterations) : 1;
      record = newton.solve(reference, [&](unsigned int it) { return it == 0 && (!in_step || first_of_step); }, start);
      if (in_step && first_of_step && record.converged)
        first_solve_iterations = record.iterations();
      record.load       = load;
      if (in_step)
        step_reference = reference;
      if (record.converged)
        return true;
    }
    catch (const RunError &e)
    {
      // An inverted trial state or a failed linear solve: the step is retried with a smaller
      // increment (and a fresh preconditioner).
      failure = e.what();
    }
    solid.restore(start);
    return false;
  }

  std::vector<NewtonRecord> SolidDriver::ramp(const std::function<void(const std::string &)> &report,
                                              const std::function<void(double)>             &progress)
  {
    std::vector<NewtonRecord> records;
    const double              nominal = 1.0 / p.load_steps, largest = growth_limit * nominal;
    double                    load = 0, step = nominal;
    unsigned int              halvings = 0, successes = 0;
    while (load < 1 - 1e-12)
    {
      NewtonRecord record;
      record.load = std::min(1.0, load + step);
      solid.set_load(record.load);
      if (attempt(record, false))
      {
        load     = record.load;
        halvings = 0; // the limit is per load level: a later hard stretch gets its own halvings
        std::ostringstream line;
        line << "load " << load << ": " << record.iterations() << " Newton iterations, " << record.history();
        report(line.str());
        records.push_back(record);
        if (progress)
          progress(load);
        // Two easy steps in a row (at most 5 iterations) let the step double, up to the limit.
        if (++successes >= 2 && step < largest && record.residuals.size() <= 6)
          step = std::min(largest, 2 * step), successes = 0;
        continue;
      }
      successes = 0;
      if (++halvings > p.max_step_halvings)
        throw RunError("mechanics: Newton did not converge at load factor " + std::to_string(record.load) +
                       " after " + std::to_string(p.max_step_halvings) + " halvings of the load step in a row");
      step /= 2;
      report("load " + std::to_string(record.load) + ": " + record.history());
      report("load " + std::to_string(record.load) + ": Newton failed (" + why_failed() +
             "), load step halved to " + std::to_string(step));
    }
    solid.set_load(1);
    return records;
  }

  std::string SolidDriver::why_failed()
  {
    const std::string why =
      failure.empty() ? "no convergence in " + std::to_string(p.max_newton_iterations) + " iterations" : failure;
    failure.clear();
    return why;
  }

  void SolidDriver::start_time_stepping(double dt)
  {
    solid.start_time_stepping(dt);
    linear.reuse_factorisation(true);
    steps_taken    = 0;
    step_reference = 0;
  }

  void SolidDriver::save(CheckpointWriter &out)
  {
    solid.save(out);
    out.add("solid step counts", {double(steps_taken), double(first_solve_iterations)});
    linear.reuse_factorisation(true);
  }

  void SolidDriver::restore(const CheckpointReader &in, double dt)
  {
    start_time_stepping(dt);
    solid.restore(in);
    // The first solve's expected iterations decide which iterate's tangent the cavity
    // sensitivity uses: a restart continues with the same.
    const std::vector<double> counts = in.get("solid step counts");
    steps_taken                      = long(counts.at(0));
    first_solve_iterations           = unsigned(counts.at(1));
  }

  NewtonRecord SolidDriver::solve_step(bool predicted)
  {
    if (!solid.time_stepping())
      throw RunError("SolidDriver::solve_step: start_time_stepping first");
    // A step's first solve starts from the extrapolation 2 d^n - d^{n-1}, which is d^{n+1} to
    // O(dt^2); its cavity iterations start from the last iterate. A guess past the true state
    // can invert cells in the fast phases: then the step starts again from d^n. The tolerance is
    // relative to the step's first residual, which the better guess makes smaller, so the
    // extrapolated solve is, if anything, converged further.
    NewtonRecord record;
    if (step_reference == 0 && steps_taken > 1)
    {
      dealii::PETScWrappers::MPI::Vector guess = solid.previous_state();
      guess.sadd(2.0, -1.0, solid.older_state());
      solid.restore(guess);
      if (attempt(record, true))
        return record;
      ++rejected;
      solid.restore(solid.previous_state());
      step_reference = 0;
    }
    if (!attempt(record, true, predicted))
      throw RunError("mechanics: Newton did not converge in time step " + std::to_string(steps_taken + 1) + " (" +
                     why_failed() + ")");
    return record;
  }

  dealii::PETScWrappers::MPI::Vector SolidDriver::pressure_sensitivity(unsigned int id)
  {
    Timers::Scope                      scope(timers.section("pressure sensitivity"));
    dealii::PETScWrappers::MPI::Vector dR = solid.owned_vector(), sensitivity = solid.owned_vector();
    solid.pressure_derivative(id, dR);
    dR *= -1;
    linear.solve(dR, sensitivity, p.linear_tolerance, false);
    return sensitivity;
  }

  void SolidDriver::accept_step()
  {
    solid.accept_step();
    ++steps_taken;
    step_reference = 0;
  }
} // namespace heart::mechanics
