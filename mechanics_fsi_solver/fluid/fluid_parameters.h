#pragma once

#include "valve_parameters.h"
#include "vms_les_element.h"

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/point.h>

#include <map>
#include <string>
#include <vector>

namespace heart::mechanics
{
  /// The blood-flow block's parameters (subsection Mechanics/Fluid): the model, the boundary
  /// conditions of the sections, the prescribed mesh motion and the solvers. It declares and
  /// parses itself; every bad value is an InputError naming the key.
  struct FluidParameters
  {
    /// ρ, μ, C_I, the viscous form, Δt (from the scene) and the time scheme: Newton (implicit
    /// advection, the reference paper's eq. fsi-time-discrete) or semi-implicit (advecting
    /// velocity and fine-scale factor extrapolated: one linear solve per step).
    VmsLesElement::Parameters element;

    /// No-slip boundaries: u = u_ALE (the mesh velocity; zero on a fixed mesh).
    std::vector<unsigned int> walls;
    /// Boundaries with a prescribed velocity, the components' expressions of x, y, z [m] (the
    /// reference position: sections do not move), t [s].
    std::vector<unsigned int> velocity_boundaries;
    std::string               velocity_function = "0; 0; 0";
    /// Neumann sections: boundary id -> p_N(t) [Pa] (σn = -p_N n), with backflow stabilisation.
    std::map<unsigned int, std::string> pressure_boundaries;
    /// The sections whose p_N comes from circulation_solver: id -> true for p_in (the vein
    /// sections; Q_PV flows in through them), false for p_out (the aortic section, Q_AV).
    std::map<unsigned int, bool> circulation_sections;
    double                              backflow_beta = 1; ///< β of the reference paper
    /// d_ALE(x, y, z, t) [m], three expressions; empty: a fixed mesh.
    std::string mesh_motion;
    /// A wall or velocity boundary on which the force the fluid exerts gives drag and lift (the
    /// DFG obstacle), or -1.
    int force_boundary = -1;
    /// Drag and lift coefficients are the force over this [N] (DFG: ρ Ū² D H / 2).
    double force_scale = 1;
    /// Points whose pressure goes to the time series (DFG: the front and back of the cylinder),
    /// located once in the reference mesh: on a moving mesh they follow the mesh.
    std::vector<dealii::Point<3>> pressure_points;
    /// An exact velocity u(x, y, z, t) (current position) to measure the error against: three
    /// expressions, or "womersley" (WomersleyFlow with the values below); empty: none.
    std::string reference_velocity;
    double      womersley_gradient = 1000, womersley_omega = 7.853981634, womersley_radius = 0.005;
    /// Start from the reference velocity at t = 0 instead of rest.
    bool initial_reference = false;

    unsigned int max_newton_iterations = 10;
    double       newton_tolerance      = 1e-8; ///< on |R| relative to the step's first residual
    double       linear_tolerance      = 1e-6; ///< GMRES, relative
    /// When the block preconditioner is rebuilt: when stale (FluidLinearSolver::solve), at
    /// the first Newton iteration of every step, or at every iteration.
    enum class Rebuild
    {
      stale,
      step,
      iteration
    };
    Rebuild rebuild = Rebuild::stale;
    /// The velocity block's preconditioner: ILU (small steps) or AMG (large steps, steady flow).
    bool velocity_amg = false;
    /// The RIIS valves and what opens and closes them.
    ValveParameters valves;

    static void            declare(dealii::ParameterHandler &prm);
    static FluidParameters parse(dealii::ParameterHandler &prm, const std::string &file, double time_step);
  };
} // namespace heart::mechanics
