#include "ale_parameters.h"

#include "errors.h"
#include "scene.h"

#include <algorithm>

namespace heart::ale
{
  void AleParameters::declare(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.declare_entry("Lifting", "nonlinear", Selection("nonlinear|harmonic"),
                      "nonlinear: the reference paper's fictitious solid P = (1/q)(I - (F F^T)^-1), q the "
                      "element quality (Newton, GMRES + AMG). harmonic: the vector Laplacian (CG + AMG), "
                      "stiffened by Stiffening exponent.");
    prm.declare_entry("Stiffening exponent", "0", Double(0, 4),
                      "chi of the harmonic lifting's stiffening (V_0/V)^chi (Stein, Tezduyar & Benney 2003); "
                      "0: none.");
    prm.declare_entry("Formulation", "total", Selection("total|incremental"),
                      "total: d_ALE from the reference mesh. incremental: the harmonic lifting of the "
                      "step's increment on the last step's mesh (the nonlinear lifting is total).");
    prm.declare_entry("Moving boundaries", "20", Anything(), "Ids where d_ALE = the wall displacement (Sigma).");
    prm.declare_entry("Fixed boundaries", "12, 13", Anything(), "Ids where d_ALE = 0 (the vein and aortic sections).");
    prm.declare_entry("Boundary displacement", "0; 0; 0", Anything(),
                      "d [m] on the Moving boundaries: d_x; d_y; d_z of x, y, z [m] (reference position) and "
                      "t [s].");
    prm.declare_entry("Wall displacement source", "function", Selection("function|mechanics"),
                      "function: Boundary displacement. mechanics: d^n on Sigma from mechanics_fsi_solver "
                      "(channel d_Sigma; the scene must name mechanics); d_ALE goes back on channel d_ALE.");
    prm.declare_entry("Newton maximum iterations", "20", Integer(1, 200));
    prm.declare_entry("Newton tolerance", "1e-8", Double(1e-14, 1), "On |R| relative to the step's first residual.");
    prm.declare_entry("Linear tolerance", "1e-8", Double(1e-14, 1), "GMRES or CG, relative.");
    prm.declare_entry("Preconditioner rebuild", "step", Selection("step|stale"),
                      "step: a new AMG hierarchy every step. stale: kept while it converges.");
  }

  AleParameters AleParameters::parse(dealii::ParameterHandler &prm, const SceneSettings &scene)
  {
    const std::string &f = scene.file;
    AleParameters      p;
    const std::string key = "ALE/";
    p.lifting     = prm.get("Lifting") == "nonlinear" ? Lifting::nonlinear : Lifting::harmonic;
    p.stiffening  = prm.get_double("Stiffening exponent");
    p.incremental = prm.get("Formulation") == "incremental";
    if (p.incremental && p.lifting == Lifting::nonlinear)
      throw InputError(f, key + "Formulation", "incremental",
                       "the nonlinear lifting is posed on the reference mesh (total); use Lifting = harmonic");
    if (p.stiffening != 0 && p.lifting == Lifting::nonlinear)
      throw InputError(f, key + "Stiffening exponent", prm.get("Stiffening exponent"),
                       "applies to the harmonic lifting; the nonlinear one stiffens by its quality q");
    p.moving = parse_ids(prm.get("Moving boundaries"), f, key + "Moving boundaries");
    p.fixed  = prm.get("Fixed boundaries").empty() ? std::vector<unsigned int>()
                                                    : parse_ids(prm.get("Fixed boundaries"), f, key + "Fixed boundaries");
    for (const unsigned int id : p.moving)
      if (std::count(p.fixed.begin(), p.fixed.end(), id))
        throw InputError(f, key + "Fixed boundaries", prm.get("Fixed boundaries"),
                         "names the id " + std::to_string(id) + ", which is also a Moving boundary");
    p.boundary_displacement = prm.get("Boundary displacement");
    check_function(p.boundary_displacement, 3, true, f, key + "Boundary displacement");
    p.wall_from_mechanics = prm.get("Wall displacement source") == "mechanics";
    if (p.wall_from_mechanics && !scene.names_participant("mechanics"))
      throw InputError(f, key + "Wall displacement source", "mechanics",
                       "needs the participant 'mechanics' in Scene/Participants");
    p.max_newton_iterations = prm.get_integer("Newton maximum iterations");
    p.newton_tolerance      = prm.get_double("Newton tolerance");
    p.linear_tolerance      = prm.get_double("Linear tolerance");
    p.rebuild_every_step    = prm.get("Preconditioner rebuild") == "step";
    return p;
  }
} // namespace heart::ale
