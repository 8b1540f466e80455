#include "fsi_parameters.h"

#include "errors.h"

#include <deal.II/base/utilities.h>

#include <algorithm>

namespace heart::mechanics
{
  void FsiParameters::declare(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("FSI");
    prm.declare_entry("Block preconditioner", "solid first",
                      Selection("lower triangular|solid first|symmetric|diagonal"),
                      "How GMRES's preconditioner combines the fluid and solid blocks (FsiLinearSolver): "
                      "solid first (solid, then fluid with the wall's velocity; a third of the reference "
                      "paper's GMRES iterations on the left heart with closed valves, docs/fsi.md), "
                      "lower triangular (fluid, then solid with the fluid's traction; the reference paper), "
                      "symmetric (block symmetric Gauss-Seidel), diagonal (no coupling).");
    prm.declare_entry("Newton tolerance", "1e-8", Double(1e-14, 1), "On |R| relative to the step's first residual.");
    prm.declare_entry("Newton maximum iterations", "15", Integer(1, 200));
    prm.declare_entry("Linear tolerance", "1e-8", Double(1e-14, 1), "GMRES, relative.");
    prm.declare_entry("Preconditioner rebuild", "stale", Selection("stale|step"),
                      "stale: the block preconditioner is kept across steps until GMRES needs more than "
                      "twice its first iterations. step: rebuilt at every step's first Newton iteration.");
    prm.declare_entry("Wave stations", "", Anything(),
                      "z [m] of the stations along the tube's axis, ','-separated: the wall's radial "
                      "displacement (at the Tube radius) and the axis pressure there go to fsi.csv, and the "
                      "pressure wave's arrival times there give its speed.");
    prm.declare_entry("Tube radius", "0.005", Double(1e-5, 1), "Inner radius of the tube [m].");
    prm.declare_entry("Tube wall thickness", "0", Double(0, 1),
                      "[m]; with it the summary has the Moens-Korteweg speed of the wall (0: none).");
    prm.leave_subsection();
  }

  FsiParameters FsiParameters::parse(dealii::ParameterHandler &prm, const std::string &file)
  {
    FsiParameters p;
    prm.enter_subsection("FSI");
    p.coupling              = FsiLinearSolver::parse(prm.get("Block preconditioner"));
    p.newton_tolerance      = prm.get_double("Newton tolerance");
    p.max_newton_iterations = prm.get_integer("Newton maximum iterations");
    p.linear_tolerance      = prm.get_double("Linear tolerance");
    p.rebuild_every_step    = prm.get("Preconditioner rebuild") == "step";
    for (const std::string &z : dealii::Utilities::split_string_list(prm.get("Wave stations"), ','))
    {
      try
      {
        p.stations.push_back(std::stod(z));
      }
      catch (const std::exception &)
      {
        throw InputError(file, "Mechanics/FSI/Wave stations", z, "is not a number");
      }
    }
    if (!std::is_sorted(p.stations.begin(), p.stations.end()))
      throw InputError(file, "Mechanics/FSI/Wave stations", prm.get("Wave stations"), "must increase along the axis");
    p.tube_radius    = prm.get_double("Tube radius");
    p.wall_thickness = prm.get_double("Tube wall thickness");
    prm.leave_subsection();
    return p;
  }
} // namespace heart::mechanics
