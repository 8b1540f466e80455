#include "fluid_parameters.h"

#include "errors.h"
#include "scene.h"

#include <algorithm>
#include <cmath>

namespace heart::mechanics
{
  void FluidParameters::declare(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("Fluid");
    prm.declare_entry("Density", "1060", Double(1, 1e5), "rho_f [kg/m^3] (reference paper table).");
    prm.declare_entry("Viscosity", "3.5e-3", Double(1e-7, 1e3), "mu_f [Pa s] (reference paper table).");
    prm.declare_entry("Time scheme", "newton", Selection("newton|semi-implicit"),
                      "newton: BDF1 with implicit advection, Newton's method (the paper). semi-implicit: the "
                      "advecting velocity and the fine scales' first factor from u^n, one linear solve per step.");
    prm.declare_entry("Viscous form", "symmetric", Selection("symmetric|laplacian"),
                      "symmetric: 2 mu eps(u):eps(v), the paper's stress. laplacian: mu grad u:grad v (exact "
                      "natural condition of developed pipe flow on Neumann sections).");
    prm.declare_entry("Inverse estimate constant", "30", Double(1, 1e4), "C_I of tau_M (docs/fluid.md).");
    prm.declare_entry("Grad-div scale", "1", Double(0, 100),
                      "gamma of tau_C = gamma / (tau_M tr G), the grad-div term's coefficient: 1 is the "
                      "paper's VMS-LES; 0 turns the term off (docs/fluid.md: its effect on the DFG drag).");
    prm.declare_entry("Wall boundaries", "20", Anything(), "No-slip ids, u = u_ALE (comma-separated).");
    prm.declare_entry("Velocity boundaries", "", Anything(), "Ids with a prescribed velocity.");
    prm.declare_entry("Velocity function", "0; 0; 0", Anything(),
                      "u_x; u_y; u_z [m/s] of x, y, z [m] and t [s] on the Velocity boundaries.");
    prm.declare_entry("Pressure boundaries", "", Anything(),
                      "Neumann sections 'id: p_N(t) [Pa]' separated by ';' (sigma n = -p_N n, with backflow "
                      "stabilisation). p_N = p_in or p_out: from circulation_solver (the scene must name "
                      "circulation); Q_PV is the flow in through the p_in sections, Q_AV out through p_out.");
    prm.declare_entry("Backflow beta", "1", Double(0, 10),
                      "beta of the backflow stabilisation rho beta/2 |u.n|_- u on the Pressure boundaries "
                      "(the paper: 1; 0 turns it off).");
    prm.declare_entry("Mesh motion", "", Anything(),
                      "d_ALE [m]: three expressions of x, y, z [m] (reference position) and t [s]; empty: a "
                      "fixed mesh. The wall velocity is then the mesh velocity.");
    prm.declare_entry("Force boundary", "", Anything(), "Id whose drag and lift are reported (DFG: 40).");
    prm.declare_entry("Force coefficient scale", "1", Double(1e-300),
                      "Drag and lift coefficients are the force on the Force boundary over this [N] (DFG: "
                      "rho Ubar^2 D H / 2 = 8.2e-4).");
    prm.declare_entry("Pressure points", "", Anything(), "Points [m] 'x, y, z' separated by ';' whose pressure is recorded.");
    prm.declare_entry("Reference velocity", "", Anything(),
                      "An exact solution u_x; u_y; u_z [m/s] of x, y, z [m] (current position) and t [s]: its "
                      "L2 and largest nodal errors go to the time series (empty: none).");
    prm.declare_entry("Womersley pressure gradient", "1000", Double(0),
                      "P_hat [Pa/m] of -dp/dz = P_hat cos(omega t), for Reference velocity = womersley.");
    prm.declare_entry("Womersley angular frequency", "7.853981634", Double(1e-6), "omega [1/s] (default: 0.8 s period).");
    prm.declare_entry("Womersley radius", "0.005", Double(1e-6), "Pipe radius R [m] (axis z).");
    prm.declare_entry("Initial velocity", "rest", Selection("rest|reference"),
                      "rest: u = 0 at t = 0. reference: the Reference velocity at t = 0.");
    prm.declare_entry("Newton maximum iterations", "10", Integer(1, 100));
    prm.declare_entry("Newton tolerance", "1e-8", Double(1e-14, 1),
                      "On |R| relative to the time step's first residual.");
    prm.declare_entry("Linear tolerance", "1e-6", Double(1e-14, 1), "GMRES, relative.");
    prm.declare_entry("Velocity preconditioner", "ilu", Selection("ilu|amg"),
                      "Of the velocity block in the block-triangular preconditioner: ilu (block-Jacobi "
                      "ILU(0); the mass-dominated blocks of cardiac time steps) or amg (BoomerAMG; large time "
                      "steps and steady flow, where ILU's iterations grow with refinement).");
    prm.declare_entry("Preconditioner rebuild", "stale", Selection("stale|step|iteration"),
                      "Rebuild the block preconditioner when a reused one has gone stale (a solve needs more "
                      "than twice the iterations, plus 5, of the first after the last rebuild), once per time "
                      "step, or at every Newton iteration.");
    ValveParameters::declare(prm);
    prm.leave_subsection();
  }

  FluidParameters FluidParameters::parse(dealii::ParameterHandler &prm, const std::string &f, double time_step)
  {
    FluidParameters p;
    prm.enter_subsection("Fluid");
    const std::string key = "Mechanics/Fluid/";
    p.element.density   = prm.get_double("Density");
    p.element.viscosity = prm.get_double("Viscosity");
    p.element.c_inverse = prm.get_double("Inverse estimate constant");
    p.element.grad_div_scale = prm.get_double("Grad-div scale");
    p.element.dt        = time_step;
    p.element.symmetric_stress = prm.get("Viscous form") == "symmetric";
    p.element.newton    = prm.get("Time scheme") == "newton";
    p.walls             = parse_ids(prm.get("Wall boundaries"), f, key + "Wall boundaries");
    p.velocity_boundaries = parse_ids(prm.get("Velocity boundaries"), f, key + "Velocity boundaries");
    p.velocity_function   = prm.get("Velocity function");
    check_function(p.velocity_function, 3, true, f, key + "Velocity function");
    for (const std::string &item : dealii::Utilities::split_string_list(prm.get("Pressure boundaries"), ';'))
    {
      const auto colon = item.find(':');
      if (colon == std::string::npos)
        throw InputError(f, key + "Pressure boundaries", item, "each entry reads 'id: p_N(t)'");
      const auto ids = parse_ids(item.substr(0, colon), f, key + "Pressure boundaries");
      if (ids.size() != 1 || p.pressure_boundaries.count(ids[0]))
        throw InputError(f, key + "Pressure boundaries", item, "each entry names one id, and each id once");
      const unsigned int id     = ids[0];
      p.pressure_boundaries[id] = dealii::Utilities::trim(item.substr(colon + 1));
      if (p.pressure_boundaries[id] == "p_in" || p.pressure_boundaries[id] == "p_out")
        p.circulation_sections[id] = p.pressure_boundaries[id] == "p_in";
      else
        check_function(p.pressure_boundaries[id], 1, false, f, key + "Pressure boundaries");
    }
    p.backflow_beta = prm.get_double("Backflow beta");
    p.mesh_motion   = prm.get("Mesh motion");
    if (!p.mesh_motion.empty())
      check_function(p.mesh_motion, 3, true, f, key + "Mesh motion");
    const auto force = parse_ids(prm.get("Force boundary"), f, key + "Force boundary");
    if (force.size() > 1)
      throw InputError(f, key + "Force boundary", prm.get("Force boundary"), "one id at most");
    p.force_boundary = force.empty() ? -1 : int(force[0]);
    p.force_scale = prm.get_double("Force coefficient scale");
    for (const std::string &item : dealii::Utilities::split_string_list(prm.get("Pressure points"), ';'))
      p.pressure_points.push_back(parse_point(item, f, key + "Pressure points"));
    p.reference_velocity = prm.get("Reference velocity");
    if (!p.reference_velocity.empty() && p.reference_velocity != "womersley")
      check_function(p.reference_velocity, 3, true, f, key + "Reference velocity");
    p.womersley_gradient = prm.get_double("Womersley pressure gradient");
    p.womersley_omega    = prm.get_double("Womersley angular frequency");
    p.womersley_radius   = prm.get_double("Womersley radius");
    if (p.reference_velocity == "womersley")
    {
      // The Bessel series of WomersleyFlow is accurate for |Λ r/R| = α up to about 20.
      const double alpha = p.womersley_radius * std::sqrt(p.womersley_omega * p.element.density / p.element.viscosity);
      if (alpha > 20)
        throw InputError(f, key + "Womersley angular frequency", prm.get("Womersley angular frequency"),
                         "gives alpha = " + std::to_string(alpha) + " > 20, beyond the series of WomersleyFlow");
    }
    p.initial_reference  = prm.get("Initial velocity") == "reference";
    if (p.initial_reference && p.reference_velocity.empty())
      throw InputError(f, key + "Initial velocity", "reference", "needs a Reference velocity");
    p.max_newton_iterations  = prm.get_integer("Newton maximum iterations");
    p.newton_tolerance       = prm.get_double("Newton tolerance");
    p.linear_tolerance       = prm.get_double("Linear tolerance");
    p.rebuild = prm.get("Preconditioner rebuild") == "iteration" ? Rebuild::iteration
                : prm.get("Preconditioner rebuild") == "step"    ? Rebuild::step
                                                                 : Rebuild::stale;
    p.velocity_amg           = prm.get("Velocity preconditioner") == "amg";
    p.valves                 = ValveParameters::parse(prm, f);
    prm.leave_subsection();
    // Every boundary id may have one condition only.
    std::map<unsigned int, int> uses;
    for (unsigned int id : p.walls)
      ++uses[id];
    for (unsigned int id : p.velocity_boundaries)
      ++uses[id];
    for (const auto &[id, expression] : p.pressure_boundaries)
      ++uses[id];
    for (const auto &[id, n] : uses)
      if (n > 1)
        throw InputError(f, key + "Wall boundaries", std::to_string(id),
                         "this id has more than one of wall, velocity and pressure conditions");
    if (p.force_boundary >= 0 && !std::count(p.walls.begin(), p.walls.end(), unsigned(p.force_boundary)) &&
        !std::count(p.velocity_boundaries.begin(), p.velocity_boundaries.end(), unsigned(p.force_boundary)))
      throw InputError(f, key + "Force boundary", std::to_string(p.force_boundary),
                       "is not a Wall or Velocity boundary (the force is read from their constrained DoFs)");
    if (p.pressure_boundaries.empty())
      throw InputError(f, key + "Pressure boundaries", "",
                       "needs at least one Neumann section (with velocity conditions everywhere the pressure is "
                       "undetermined)");
    return p;
  }
} // namespace heart::mechanics
