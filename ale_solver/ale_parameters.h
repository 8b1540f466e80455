#pragma once

#include "scene.h"

#include <deal.II/base/parameter_handler.h>

#include <string>
#include <vector>

namespace heart::ale
{
  /// One lifting operator with its options.
  struct LiftingChoice
  {
    enum class Lifting
    {
      nonlinear,     ///< the reference paper's quality-weighted fictitious solid
      harmonic,      ///< the vector Laplacian, optionally stiffened (Stein et al. 2003)
      linear_elastic ///< the pseudo-solid, optionally stiffened
    };
    Lifting lifting = Lifting::nonlinear;
    /// χ of the linear liftings' stiffening (V_0 / V)^χ; 0: none.
    double stiffening = 0;
    /// Posed on the mesh of the last step for the increment (linear liftings), or on the
    /// reference mesh for the total displacement (always for the nonlinear lifting: the
    /// paper's equation).
    bool incremental = false;

    bool        linear() const { return lifting != Lifting::nonlinear; }
    /// "nonlinear", "harmonic chi=1 incremental", ...: the syntax of ALE/Compare liftings.
    std::string label() const;
    /// The label as a folder name ("harmonic_chi1_incremental").
    std::string folder() const;
    /// Reads a label; a bad one is an InputError naming the key.
    static LiftingChoice parse(const std::string &text, const std::string &file, const std::string &key);
    /// The combinations that make no sense are an InputError naming the key.
    void check(const std::string &file, const std::string &key, const std::string &value) const;
  };

  /// ale_solver's parameters (subsection ALE): the lifting operator, the boundaries and their
  /// displacement, the solvers, and the comparison of liftings of the stress test. It declares
  /// and parses itself; a bad value is an InputError naming the key.
  struct AleParameters
  {
    LiftingChoice choice;
    double        poisson_ratio = 0.3; ///< of the linear elastic lifting
    /// Boundaries that follow the wall (Σ) and boundaries held at 0 (the sections).
    std::vector<unsigned int> moving{20}, fixed{12, 13};
    /// The wall displacement [m]: three expressions of x, y, z [m] (reference position) and t [s].
    std::string boundary_displacement = "0; 0; 0";
    /// The wall displacement comes from the function above, or from mechanics_fsi_solver
    /// (channel d_Sigma, d^n at the fluid's Σ vertices).
    bool wall_from_mechanics = false;
    /// The fluid subdomain whose volume change is the ejection fraction (0: the whole domain).
    unsigned int cavity_subdomain = 0;
    /// The stress test: each lifting in turn on the same wall motion until it fails (empty:
    /// the one lifting above), and the ejection fraction at which their qualities are compared.
    std::vector<LiftingChoice> compare;
    double                     compare_at_ejection = 0.6;

    /// The first guess inside: extrapolated linearly from the last two steps, or the last step's.
    bool extrapolate = true;

    unsigned int max_newton_iterations = 20;
    double       newton_tolerance      = 1e-6;  ///< on |R| relative to the step's first residual
    double       linear_tolerance      = 1e-3;  ///< Krylov, relative
    /// The AMG hierarchy: rebuilt at every step, or kept while it converges.
    bool rebuild_every_step = true;

    static void          declare(dealii::ParameterHandler &prm);
    static AleParameters parse(dealii::ParameterHandler &prm, const SceneSettings &scene);
  };
} // namespace heart::ale
