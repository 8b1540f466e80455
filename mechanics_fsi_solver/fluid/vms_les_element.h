#pragma once

#include <array>

namespace heart::mechanics
{
  /// The element terms of the incompressible Navier–Stokes equations in ALE form with the
  /// VMS-LES model (Bazilevs et al. 2007, CMAME 197:173; in the advective form and with the
  /// semi-implicit variant of Forti & Dedè 2015, Comput Fluids 117:168; reference paper sec. 2.6
  /// and eq. fsi-time-discrete), on one P1-P1 tetrahedron, BDF1 in time. docs/fluid.md writes
  /// every term out. Plain C++, so that each term can be checked against finite differences
  /// of the residual without a mesh.
  ///
  /// The element's 16 DoFs are (u_x, u_y, u_z, p) of vertex 0, then of vertex 1, ... (the
  /// order of deal.II's FESystem(FE_SimplexP(1), 4) on a tetrahedron).
  class VmsLesElement
  {
  public:
    static constexpr unsigned int n_dofs = 16;
    using Vector                         = std::array<double, n_dofs>;
    using Matrix                         = std::array<std::array<double, n_dofs>, n_dofs>;
    using Vertices                       = std::array<std::array<double, 3>, 4>;

    struct Parameters
    {
      double density   = 1060;   ///< ρ_f [kg/m^3] (reference paper table)
      double viscosity = 3.5e-3; ///< μ_f [Pa s] (reference paper table)
      double dt        = 2e-4;   ///< [s]
      /// C_I of τ_M for linear elements: 30 (LifeV, Forti & Dedè 2015's code; FEniCS solvers).
      double c_inverse = 30;
      /// A factor on τ_C, the grad-div (LSIC) term's coefficient: 1 is the model of Bazilevs
      /// et al. 2007 and the reference paper; docs/fluid.md measures what it does to the DFG drag.
      double grad_div_scale = 1;
      /// Newton: the advecting velocity and the fine scales' first factor are the unknown
      /// (the Jacobian differentiates them). Semi-implicit: they are the extrapolated state,
      /// held fixed, and the element is linear in the unknown.
      bool newton = true;
      /// The viscous term: 2μ ε(u):ε(v) (the paper's σ_f), or μ ∇u:∇v. Equal in the strong form
      /// of incompressible flow; they differ in the natural condition of a Neumann section,
      /// which the laplacian form makes exact for developed pipe flow (Womersley).
      bool symmetric_stress = true;
    };

    /// The state an element sees: the current iterate (u, p), the velocity u^n of the last
    /// step, the advecting state (w, p_w) of the semi-implicit variant (ignored with Newton),
    /// and the mesh velocity u_ALE (3 per vertex). Everything DoF-ordered as above; the
    /// pressure slots of u_old and u_ale are not read.
    struct State
    {
      Vector u{}, u_old{}, w{}, u_ale{};
      /// σ, the cell mean of the valves' resistance (R/ε) δ_ε(φ) [kg/(m^3 s)] (RiisValve). Its
      /// Galerkin term is the caller's (a finer quadrature than this element's); here it enters
      /// the strong residual and τ_M, so that the fine scales do not carry flow through a valve.
      double resistance = 0;
      /// The cell mean of σ u_Γ, the valves' velocity weighted by their resistance [Pa/m]
      /// (zero unless Mechanics/Fluid/Valves/Valve velocity is on).
      std::array<double, 3> resistive_forcing{};
    };

    /// Stabilisation parameters of one point, kept by the Jacobian as constants.
    struct Tau
    {
      double momentum = 0, continuity = 0;
    };

    explicit VmsLesElement(const Parameters &p) : p(p) {}

    /// The signed volume of a tetrahedron (positive for the mesh's orientation).
    static double volume(const Vertices &x);
    /// The barycentric coordinates of the element's quadrature points: the 4-point rule of
    /// degree 2 (equal weights V/4), exact for every term once τ is fixed.
    static const double quadrature[4][4];

    /// Residual R (and with `K` the Jacobian ∂R/∂U, τ held fixed) of the element at the
    /// vertices `x` of its current configuration; R and K are overwritten. With `tau` given,
    /// the four quadrature points' τ are taken from it instead of computed (so that a
    /// finite-difference check sees the same constants as the Jacobian); `tau_out` (if given)
    /// gets the ones used. Returns the element volume; a non-positive volume (an inverted or
    /// flat element) returns it without touching R and K.
    double evaluate(const Vertices &x, const State &s, Vector &R, Matrix *K, const std::array<Tau, 4> *tau = nullptr,
                    std::array<Tau, 4> *tau_out = nullptr) const;

    /// τ_M and τ_C at a point with advecting velocity a (kinematic form of Bazilevs 2007):
    /// τ_M = (4/Δt² + a·G a + C_I ν² G:G + (σ/ρ)²)^(-1/2), τ_C = γ/(τ_M tr G), with G the element
    /// metric (see metric()), γ the Grad-div scale and σ the valves' resistance (a reaction
    /// term's share of τ_M, as in Codina 2002, CMAME 191:4295).
    Tau stabilisation(const std::array<std::array<double, 3>, 3> &G, const std::array<double, 3> &a,
                      double resistance = 0) const;

    /// The metric G = (∂ξ/∂x)ᵀ(∂ξ/∂x) of the map from the unit simplex, averaged over the four
    /// choices of the simplex's origin vertex so that it does not depend on the vertex order:
    /// G = (3/4) Σ_{a=0..3} ∇λ_a ∇λ_aᵀ, from the barycentric gradients ∇λ_a.
    static std::array<std::array<double, 3>, 3> metric(const std::array<std::array<double, 3>, 4> &gradients);

    /// The Neumann section terms on one face: the pressure p_N (σn = -p_N n) and the backflow
    /// stabilisation of the reference paper, σn = -p_N n + β ρ/2 |u·n|₋ u with
    /// |u·n|₋ = min(u·n, 0) (Bertoglio et al. 2018). `face` holds the cell's local vertices
    /// of the face, `area_normal` the outward unit normal times the face area. Semi-implicitly
    /// |w·n|₋ u, with the advecting state w, keeps the step linear. Adds to R (and K).
    void add_neumann_face(const std::array<unsigned int, 3> &face, const std::array<double, 3> &area_normal,
                          double pressure, double beta, const Vector &u, const Vector &w, Vector &R,
                          Matrix *K) const;

  private:
    /// The semi-implicit Jacobian's terms at one point (weights dx, τ; a·∇N_b and r_w·∇N_b):
    /// the Newton terms without the derivatives of the advecting state, which it holds fixed.
    void add_semi_implicit_point(const double *N, const std::array<std::array<double, 3>, 4> &g, const double *agb,
                                 const double *rwgb, const Tau &t, double dx, double resistance, Matrix &K) const;
    /// The Jacobian's terms that do not vary over the element (viscous, pressure, divergence).
    void add_constant_terms(const std::array<std::array<double, 3>, 4> &gradients, double volume, Matrix &K) const;

    Parameters p;
  };
} // namespace heart::mechanics
