#include "ale_parameters.h"

#include "errors.h"
#include "scene.h"

#include <deal.II/base/utilities.h>

#include <algorithm>
#include <iterator>
#include <sstream>

namespace heart::ale
{
  std::string LiftingChoice::label() const
  {
    std::ostringstream text;
    text << (lifting == Lifting::nonlinear ? "nonlinear" : lifting == Lifting::harmonic ? "harmonic" : "linear elastic");
    if (stiffening != 0)
      text << " chi=" << stiffening;
    if (incremental)
      text << " incremental";
    return text.str();
  }

  std::string LiftingChoice::folder() const
  {
    std::string name = label();
    name.erase(std::remove(name.begin(), name.end(), '='), name.end());
    std::replace(name.begin(), name.end(), ' ', '_');
    return name;
  }

  LiftingChoice LiftingChoice::parse(const std::string &text, const std::string &file, const std::string &key)
  {
    LiftingChoice            c;
    std::istringstream       words(text);
    std::vector<std::string> w{std::istream_iterator<std::string>(words), std::istream_iterator<std::string>()};
    const auto               bad = [&](const std::string &why) { return InputError(file, key, text, why); };
    std::size_t              next = 1;
    if (w.empty())
      throw bad("names no lifting");
    if (w[0] == "nonlinear")
      c.lifting = Lifting::nonlinear;
    else if (w[0] == "harmonic")
      c.lifting = Lifting::harmonic;
    else if (w[0] == "linear" && w.size() > 1 && w[1] == "elastic")
      c.lifting = Lifting::linear_elastic, next = 2;
    else
      throw bad("'" + w[0] + "' is not a lifting: nonlinear, harmonic or linear elastic");
    for (; next < w.size(); ++next)
      if (w[next] == "incremental" || w[next] == "total")
        c.incremental = w[next] == "incremental";
      else if (w[next].rfind("chi=", 0) == 0)
      {
        try
        {
          c.stiffening = std::stod(w[next].substr(4));
        }
        catch (const std::exception &)
        {
          throw bad("'" + w[next] + "': chi= needs a number");
        }
        if (!(c.stiffening >= 0 && c.stiffening <= 4))
          throw bad("chi must lie in [0, 4]");
      }
      else
        throw bad("'" + w[next] + "' is neither chi=<number>, total nor incremental");
    c.check(file, key, text);
    return c;
  }

  void LiftingChoice::check(const std::string &file, const std::string &key, const std::string &value) const
  {
    if (incremental && lifting == Lifting::nonlinear)
      throw InputError(file, key, value,
                       "the nonlinear lifting is posed on the reference mesh (total); use a linear lifting");
    if (stiffening != 0 && lifting == Lifting::nonlinear)
      throw InputError(file, key, value, "the stiffening applies to the linear liftings; the nonlinear one stiffens by its quality q");
  }

  void AleParameters::declare(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.declare_entry("Lifting", "nonlinear", Selection("nonlinear|harmonic|linear elastic"),
                      "nonlinear: the reference paper's fictitious solid P = (1/q)(I - (F F^T)^-1), q the "
                      "element quality (Newton, GMRES + AMG). harmonic: the vector Laplacian; linear elastic: "
                      "the pseudo-solid of Poisson ratio; both stiffened by Stiffening exponent (CG + AMG).");
    prm.declare_entry("Stiffening exponent", "0", Double(0, 4),
                      "chi of the linear liftings' stiffening (V_0/V)^chi (Stein, Tezduyar & Benney 2003); 0: none.");
    prm.declare_entry("Poisson ratio", "0.3", Double(0, 0.49), "nu of the linear elastic lifting (mu = 1).");
    prm.declare_entry("Formulation", "total", Selection("total|incremental"),
                      "total: d_ALE from the reference mesh. incremental: a linear lifting of the step's "
                      "increment on the last step's mesh (the nonlinear lifting is total).");
    prm.declare_entry("Moving boundaries", "20", Anything(), "Ids where d_ALE = the wall displacement (Sigma).");
    prm.declare_entry("Fixed boundaries", "12, 13", Anything(), "Ids where d_ALE = 0 (the vein and aortic sections).");
    prm.declare_entry("Boundary displacement", "0; 0; 0", Anything(),
                      "d [m] on the Moving boundaries: d_x; d_y; d_z of x, y, z [m] (reference position) and "
                      "t [s].");
    prm.declare_entry("Wall displacement source", "function", Selection("function|mechanics"),
                      "function: Boundary displacement. mechanics: d^n on Sigma from mechanics_fsi_solver "
                      "(channel d_Sigma; the scene must name mechanics); d_ALE goes back on channel d_ALE.");
    prm.declare_entry("Cavity subdomain", "0", Integer(0, 255),
                      "Fluid material id whose volume change is reported as the ejection fraction (11: the LV); "
                      "0: the whole domain.");
    prm.declare_entry("Compare liftings", "", Anything(),
                      "The stress test: a comma-separated list of liftings (nonlinear, harmonic, linear elastic, "
                      "each optionally followed by chi=<x> and incremental), run in turn on the same wall motion "
                      "until each fails; liftings.csv tabulates them. Empty: only Lifting.");
    prm.declare_entry("Compare at ejection fraction", "0.6", Double(0.01, 0.99),
                      "The ejection fraction at which Compare liftings reports each lifting's quality.");
    prm.declare_entry("Initial guess", "extrapolated", Selection("extrapolated|last step"),
                      "Each step's first guess inside the domain: 2 d_ALE^n - d_ALE^(n-1), or d_ALE^n. The "
                      "extrapolation falls back to d_ALE^n where it would invert a cell.");
    prm.declare_entry("Newton maximum iterations", "20", Integer(1, 200));
    prm.declare_entry("Newton tolerance", "1e-6", Double(1e-14, 1),
                      "On |R| relative to the step's first residual. d_ALE only has to be a valid map that "
                      "matches the wall; the fluid moves its mesh and takes the mesh velocity from the same d_ALE.");
    prm.declare_entry("Linear tolerance", "1e-3", Double(1e-14, 1),
                      "GMRES or CG, relative to the residual of the step's guess (inexact Newton for the nonlinear "
                      "lifting; the linear ones start from the extrapolated guess).");
    prm.declare_entry("Preconditioner rebuild", "step", Selection("step|stale"),
                      "step: a new AMG hierarchy every step. stale: kept while it converges. A total linear "
                      "lifting's matrix does not change: it is assembled and its AMG built once.");
  }

  AleParameters AleParameters::parse(dealii::ParameterHandler &prm, const SceneSettings &scene)
  {
    const std::string &f = scene.file;
    AleParameters      p;
    const std::string  key = "ALE/";
    const std::string  name = prm.get("Lifting");
    p.choice.lifting        = name == "nonlinear"  ? LiftingChoice::Lifting::nonlinear
                              : name == "harmonic" ? LiftingChoice::Lifting::harmonic
                                                   : LiftingChoice::Lifting::linear_elastic;
    p.choice.stiffening     = prm.get_double("Stiffening exponent");
    p.choice.incremental    = prm.get("Formulation") == "incremental";
    if (p.choice.incremental)
      p.choice.check(f, key + "Formulation", "incremental");
    p.choice.check(f, key + "Stiffening exponent", prm.get("Stiffening exponent"));
    p.poisson_ratio = prm.get_double("Poisson ratio");
    p.moving        = parse_ids(prm.get("Moving boundaries"), f, key + "Moving boundaries");
    p.fixed         = prm.get("Fixed boundaries").empty() ? std::vector<unsigned int>()
                                                          : parse_ids(prm.get("Fixed boundaries"), f, key + "Fixed boundaries");
    scene.require_boundaries(true, p.moving, key + "Moving boundaries");
    scene.require_boundaries(true, p.fixed, key + "Fixed boundaries");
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
    p.cavity_subdomain = unsigned(prm.get_integer("Cavity subdomain"));
    for (const std::string &entry : dealii::Utilities::split_string_list(prm.get("Compare liftings"), ','))
      p.compare.push_back(LiftingChoice::parse(entry, f, key + "Compare liftings"));
    if (!p.compare.empty() && p.wall_from_mechanics)
      throw InputError(f, key + "Compare liftings", prm.get("Compare liftings"),
                       "compares liftings on a prescribed wall motion; Wall displacement source must be function");
    p.compare_at_ejection   = prm.get_double("Compare at ejection fraction");
    p.extrapolate           = prm.get("Initial guess") == "extrapolated";
    p.max_newton_iterations = prm.get_integer("Newton maximum iterations");
    p.newton_tolerance      = prm.get_double("Newton tolerance");
    p.linear_tolerance      = prm.get_double("Linear tolerance");
    p.rebuild_every_step    = prm.get("Preconditioner rebuild") == "step";
    return p;
  }
} // namespace heart::ale
