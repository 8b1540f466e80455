#pragma once

#include "cell_matrix.h"
#include "fluid_dynamics.h"
#include "fsi_interface.h"
#include "newton_solver.h"
#include "solid_mechanics.h"
#include "timers.h"

#include <deal.II/lac/petsc_vector.h>

#include <vector>

namespace heart::mechanics
{
  /// The monolithic FSI system of the reference paper's eq. (fsi-time-discrete): the fluid
  /// and the solid blocks in one Newton system, the fluid's interface velocities condensed onto
  /// the solid's displacement (FsiInterface). The fluid mesh is where ale_solver put it for
  /// the step (explicit geometric coupling), so the Jacobian holds the two blocks' own
  /// Jacobians and the interface coupling, and no shape derivative of the fluid with respect
  /// to the mesh motion.
  class FsiSystem : public NonlinearBlock
  {
  public:
    FsiSystem(FluidDynamics &fluid, SolidMechanics &solid, const FsiInterface &sigma, Timers &timers);

    /// The system's matrix: the fluid's cells, the solid's, the condensed rows' diagonals.
    CellMatrix make_matrix() const;
    double     assemble(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian) override;
    /// Both blocks take their part of the increment; the fluid's interface velocities then
    /// follow the wall.
    void   update(const dealii::PETScWrappers::MPI::Vector &increment) override;
    double solution_norm() const override;
    /// The kinematic condition in the fluid's iterate: u = (d - d^n) / Δt on Σ.
    void impose_kinematic_condition();
    /// A vector of the system's layout.
    dealii::PETScWrappers::MPI::Vector system_vector() const;
    /// The wall displacement at the fluid's owned Σ velocity DoFs (what ale_solver lifts).
    const dealii::PETScWrappers::MPI::Vector &wall_at_fluid();

  private:
    FluidDynamics                     &fluid;
    SolidMechanics                    &solid;
    const FsiInterface                &sigma;
    Timers                            &timers;
    std::vector<PetscInt>              fixed;
    dealii::PETScWrappers::MPI::Vector fluid_part, solid_part, at_fluid;
  };
} // namespace heart::mechanics
