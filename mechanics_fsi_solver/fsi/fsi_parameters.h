#pragma once

#include "fluid_linear_solver.h"
#include "fsi_linear_solver.h"

#include <deal.II/base/parameter_handler.h>

#include <string>
#include <vector>

namespace heart::mechanics
{
  /// The monolithic FSI's own settings (subsection Mechanics/FSI); the fluid's are in
  /// Mechanics/Fluid and the solid's in Mechanics.
  struct FsiParameters
  {
    FsiLinearSolver::Coupling coupling = FsiLinearSolver::Coupling::solid_first;
    unsigned int max_newton_iterations = 15;
    double       newton_tolerance      = 1e-8; ///< on |R| relative to the step's first residual
    double       linear_tolerance      = 1e-8; ///< GMRES, relative
    /// Rebuild the block preconditioner at every step's first Newton iteration, or only when a
    /// reused one has gone stale (FsiLinearSolver).
    bool         rebuild_every_step    = false;
    /// Along the axis z [m]: where the wall's radial displacement and the axis pressure are
    /// recorded, and where the pressure wave's arrival is timed.
    std::vector<double> stations;
    double              tube_radius = 0.005; ///< inner radius [m]: the wall stations sit on it
    /// For the Moens–Korteweg speed in the summary [m] (0: none).
    double              wall_thickness = 0;

    static void          declare(dealii::ParameterHandler &prm);
    /// Inside subsection Mechanics; an unusable value is an InputError naming `file`.
    static FsiParameters parse(dealii::ParameterHandler &prm, const std::string &file);
  };
} // namespace heart::mechanics
