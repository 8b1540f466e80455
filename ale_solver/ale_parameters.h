#pragma once

#include "scene.h"

#include <deal.II/base/parameter_handler.h>

#include <string>
#include <vector>

namespace heart::ale
{
  /// ale_solver's parameters (subsection ALE): the lifting operator, the boundaries and their
  /// displacement, and the solvers. It declares and parses itself; a bad value is an InputError
  /// naming the key.
  struct AleParameters
  {
    enum class Lifting
    {
      nonlinear, ///< the reference paper's quality-weighted fictitious solid
      harmonic   ///< the vector Laplacian, optionally stiffened (Stein et al. 2003)
    };
    Lifting lifting = Lifting::nonlinear;
    /// χ of the harmonic lifting's stiffening (V_0 / V)^χ; 0: the plain Laplacian.
    double stiffening = 0;
    /// Posed on the mesh of the last step for the increment (harmonic), or on the reference mesh
    /// for the total displacement (always for the nonlinear lifting: the paper's equation).
    bool incremental = false;
    /// Boundaries that follow the wall (Σ) and boundaries held at 0 (the sections).
    std::vector<unsigned int> moving{20}, fixed{12, 13};
    /// The wall displacement [m]: three expressions of x, y, z [m] (reference position) and t [s].
    std::string boundary_displacement = "0; 0; 0";
    /// The wall displacement comes from the function above, or from mechanics_fsi_solver
    /// (channel d_Sigma, d^n at the fluid's Σ vertices).
    bool wall_from_mechanics = false;

    unsigned int max_newton_iterations = 20;
    double       newton_tolerance      = 1e-8;  ///< on |R| relative to the step's first residual
    double       linear_tolerance      = 1e-8;  ///< Krylov, relative
    /// The AMG hierarchy: rebuilt at every step, or kept while it converges.
    bool rebuild_every_step = true;

    static void          declare(dealii::ParameterHandler &prm);
    static AleParameters parse(dealii::ParameterHandler &prm, const SceneSettings &scene);
  };
} // namespace heart::ale
