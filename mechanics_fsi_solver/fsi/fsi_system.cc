#include "fsi_system.h"

#include "errors.h"

#include <cmath>

namespace heart::mechanics
{
  FsiSystem::FsiSystem(FluidDynamics &fluid, SolidMechanics &solid, const FsiInterface &sigma, Timers &timers)
    : fluid(fluid)
    , solid(solid)
    , sigma(sigma)
    , timers(timers)
    , fixed(sigma.fixed_rows(fluid.dirichlet_dofs(), solid.fixed_dofs()))
  {
    fluid_part = fluid.solution_space().owned_vector();
    at_fluid   = fluid.solution_space().owned_vector();
    solid_part = solid.displacement_space().owned_vector();
  }

  CellMatrix FsiSystem::make_matrix() const
  {
    return CellMatrix(fluid.solution_space().comm(), sigma.owned(),
                      {{&sigma.fluid_placement().dofs, fluid.dofs_per_cell()},
                       {&sigma.solid_placement().dofs, solid.dofs_per_cell()},
                       {&sigma.condensed_rows(), 1}},
                      1);
  }

  dealii::PETScWrappers::MPI::Vector FsiSystem::system_vector() const
  {
    return dealii::PETScWrappers::MPI::Vector(sigma.owned(), fluid.solution_space().comm());
  }

  double FsiSystem::assemble(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian)
  {
    residual                  = 0;
    const std::string fluid_rejected = fluid.add_cells(residual, jacobian, sigma.fluid_placement());
    const std::string solid_rejected = solid.add_cells(residual, jacobian, sigma.solid_placement());
    // The condensed rows' diagonals (segment 2) stay 0 until the end of the assembly makes
    // them Dirichlet rows.
    Timers::Scope     scope(timers.section("fsi assembly end (sums, Dirichlet rows)"));
    const std::string rejected = !fluid_rejected.empty() ? "fluid: " + fluid_rejected
                                 : solid_rejected.empty() ? std::string() : "solid: " + solid_rejected;
    const double norm = finish_assembly(residual, jacobian, fixed, true, "fsi", rejected, fluid.when());
    if (jacobian && fluid.low_rank().active)
      constrain(fluid.low_rank(), fixed);
    return norm;
  }

  void FsiSystem::update(const dealii::PETScWrappers::MPI::Vector &increment)
  {
    sigma.split(increment, fluid_part, solid_part);
    solid.update(solid_part);
    fluid.update(fluid_part);
    impose_kinematic_condition();
  }

  double FsiSystem::solution_norm() const { return std::hypot(fluid.solution_norm(), solid.solution_norm()); }

  void FsiSystem::impose_kinematic_condition()
  {
    solid_part = solid.state();
    solid_part -= solid.previous_state();
    sigma.to_fluid(solid_part, at_fluid);
    std::vector<double> u = sigma.at_condensed(at_fluid);
    const double        dt = fluid.time_step();
    for (double &value : u)
      value /= dt;
    fluid.impose(sigma.condensed_fluid_dofs(), u);
  }

  const dealii::PETScWrappers::MPI::Vector &FsiSystem::wall_at_fluid()
  {
    sigma.to_fluid(solid.state(), at_fluid);
    return at_fluid;
  }
} // namespace heart::mechanics
