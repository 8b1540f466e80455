// The VMS-LES element of the fluid against finite differences of its own residual (every
// term of the Jacobian, Newton and semi-implicit), and the properties the model must have:
// a uniform flow is a steady solution on any moving element, the semi-implicit element is
// linear, and the element does not depend on the order of its vertices.

#include "vms_les_element.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace heart::mechanics;

namespace
{
  using Element = VmsLesElement;

  Element::Vertices skewed_tetrahedron()
  {
    // A few mm, not aligned with the axes.
    return {{{0, 0, 0}, {2.1e-3, 0.3e-3, -0.2e-3}, {0.4e-3, 1.8e-3, 0.3e-3}, {0.2e-3, 0.5e-3, 2.4e-3}}};
  }

  Element::State random_state(std::mt19937 &rng)
  {
    std::uniform_real_distribution<double> velocity(-0.5, 0.5), pressure(-200, 200);
    Element::State                         s;
    for (unsigned int i = 0; i < Element::n_dofs; ++i)
    {
      const bool p = i % 4 == 3;
      s.u[i]       = p ? pressure(rng) : velocity(rng);
      s.u_old[i]   = p ? 0 : velocity(rng);
      s.w[i]       = p ? pressure(rng) : velocity(rng);
      s.u_ale[i]   = p ? 0 : 0.2 * velocity(rng);
    }
    return s;
  }

  Element::Parameters parameters(bool newton)
  {
    Element::Parameters p;
    p.dt     = 1e-3;
    p.newton = newton;
    return p;
  }

  /// The largest entry of |K - ΔR/ΔU| over the largest |K| entry, by central differences with
  /// the quadrature points' τ fixed.
  double jacobian_error(const Element &element, const Element::Vertices &x, Element::State s)
  {
    Element::Vector           R, Rp, Rm;
    Element::Matrix           K;
    std::array<Element::Tau, 4> tau;
    element.evaluate(x, s, R, &K, nullptr, &tau);
    double error = 0, scale = 0;
    for (unsigned int k = 0; k < Element::n_dofs; ++k)
    {
      const double h = (k % 4 == 3 ? 1.0 : 1e-4) * 1e-3, saved = s.u[k];
      s.u[k] = saved + h;
      element.evaluate(x, s, Rp, nullptr, &tau);
      s.u[k] = saved - h;
      element.evaluate(x, s, Rm, nullptr, &tau);
      s.u[k] = saved;
      for (unsigned int i = 0; i < Element::n_dofs; ++i)
      {
        error = std::max(error, std::abs(K[i][k] - (Rp[i] - Rm[i]) / (2 * h)));
        scale = std::max(scale, std::abs(K[i][k]));
      }
    }
    return error / scale;
  }
} // namespace

TEST(VmsLesElement, NewtonJacobianMatchesFiniteDifferences)
{
  std::mt19937  rng(7);
  const Element element(parameters(true));
  for (int trial = 0; trial < 5; ++trial)
    EXPECT_LT(jacobian_error(element, skewed_tetrahedron(), random_state(rng)), 1e-7);
}

TEST(VmsLesElement, SemiImplicitJacobianMatchesFiniteDifferences)
{
  std::mt19937  rng(8);
  const Element element(parameters(false));
  for (int trial = 0; trial < 5; ++trial)
    EXPECT_LT(jacobian_error(element, skewed_tetrahedron(), random_state(rng)), 1e-7);
}

TEST(VmsLesElement, JacobiansWithAValveResistanceMatchFiniteDifferences)
{
  // σ of a valve's band (R/ε δ up to 1.8e11 kg/(m^3 s)), and one comparable to ρ/Δt.
  std::mt19937 rng(21);
  for (const bool newton : {true, false})
    for (const double sigma : {1e6, 1e9})
    {
      Element::State s = random_state(rng);
      s.resistance     = sigma;
      EXPECT_LT(jacobian_error(Element(parameters(newton)), skewed_tetrahedron(), s), 1e-7)
        << (newton ? "Newton" : "semi-implicit") << ", sigma " << sigma;
    }
}

TEST(VmsLesElement, AValveResistanceStopsTheFineScalesCarryingFlow)
{
  // At rest under a pressure gradient, the continuity rows hold only the fine scales' flux
  // (PSPG, τ/ρ ∇N·∇p): a valve's resistance must shrink it by about ρ/(σ Δt).
  Element::State s{};
  const auto     x = skewed_tetrahedron();
  for (unsigned int a = 0; a < 4; ++a)
    s.u[4 * a + 3] = 1e5 * x[a][2]; // 100 Pa/mm
  Element::Vector open, closed;
  Element         element(parameters(false));
  element.evaluate(x, s, open, nullptr);
  s.resistance = 1e11;
  element.evaluate(x, s, closed, nullptr);
  double flux_open = 0, flux_closed = 0;
  for (unsigned int a = 0; a < 4; ++a)
    flux_open += std::abs(open[4 * a + 3]), flux_closed += std::abs(closed[4 * a + 3]);
  EXPECT_GT(flux_open, 0);
  EXPECT_LT(flux_closed / flux_open, 1e-4);
}

TEST(VmsLesElement, LaplacianViscousFormJacobianMatchesFiniteDifferences)
{
  std::mt19937        rng(12);
  Element::Parameters p = parameters(true);
  p.symmetric_stress    = false;
  EXPECT_LT(jacobian_error(Element(p), skewed_tetrahedron(), random_state(rng)), 1e-7);
}

TEST(VmsLesElement, SemiImplicitElementIsLinearInTheUnknown)
{
  // R(U + δ) = R(U) + K δ for any δ, not only small ones: one linear solve per step.
  std::mt19937    rng(9);
  const Element   element(parameters(false));
  Element::State  s = random_state(rng), t = random_state(rng);
  t.w = s.w, t.u_old = s.u_old, t.u_ale = s.u_ale;
  Element::Vector R, Rt;
  Element::Matrix K;
  element.evaluate(skewed_tetrahedron(), s, R, &K);
  element.evaluate(skewed_tetrahedron(), t, Rt, nullptr);
  double error = 0, scale = 0;
  for (unsigned int i = 0; i < Element::n_dofs; ++i)
  {
    double predicted = R[i];
    for (unsigned int k = 0; k < Element::n_dofs; ++k)
      predicted += K[i][k] * (t.u[k] - s.u[k]);
    error = std::max(error, std::abs(predicted - Rt[i]));
    scale = std::max(scale, std::abs(Rt[i]));
  }
  EXPECT_LT(error, 1e-12 * scale);
}

TEST(VmsLesElement, UniformFlowIsSteadyOnAMovingElement)
{
  // u = u^n = const, p = const: every strong residual vanishes whatever the mesh velocity, so
  // the element residual is zero but for the pressure's Galerkin term, which sums to zero
  // over the element's nodes (∫ p ∇·N_b summed over b).
  std::mt19937   rng(10);
  Element::State s = random_state(rng);
  for (unsigned int a = 0; a < 4; ++a)
    for (unsigned int c = 0; c < 4; ++c)
    {
      s.u[4 * a + c]     = c < 3 ? 0.3 - 0.1 * c : 0.0;
      s.u_old[4 * a + c] = s.u[4 * a + c];
      s.w[4 * a + c]     = s.u[4 * a + c];
    }
  for (const bool newton : {true, false})
  {
    Element::Vector R;
    Element(parameters(newton)).evaluate(skewed_tetrahedron(), s, R, nullptr);
    for (unsigned int i = 0; i < Element::n_dofs; ++i)
      EXPECT_NEAR(R[i], 0, 1e-14);
  }
}

TEST(VmsLesElement, IndependentOfTheVertexOrder)
{
  // An even permutation of the vertices keeps the orientation; the residual must permute with it.
  std::mt19937            rng(11);
  const Element           element(parameters(true));
  const Element::State    s = random_state(rng);
  const Element::Vertices x = skewed_tetrahedron();
  const unsigned int      order[4] = {1, 2, 0, 3};
  Element::Vertices       y;
  Element::State          t;
  for (unsigned int a = 0; a < 4; ++a)
  {
    y[a] = x[order[a]];
    for (unsigned int c = 0; c < 4; ++c)
    {
      t.u[4 * a + c]     = s.u[4 * order[a] + c];
      t.u_old[4 * a + c] = s.u_old[4 * order[a] + c];
      t.w[4 * a + c]     = s.w[4 * order[a] + c];
      t.u_ale[4 * a + c] = s.u_ale[4 * order[a] + c];
    }
  }
  Element::Vector R, Rt;
  ASSERT_GT(element.evaluate(x, s, R, nullptr), 0);
  ASSERT_GT(element.evaluate(y, t, Rt, nullptr), 0);
  for (unsigned int a = 0; a < 4; ++a)
    for (unsigned int c = 0; c < 4; ++c)
      EXPECT_NEAR(Rt[4 * a + c], R[4 * order[a] + c], 1e-12 * (1 + std::abs(R[4 * order[a] + c])));
}

TEST(VmsLesElement, InvertedElementIsReported)
{
  Element::Vertices x = skewed_tetrahedron();
  std::swap(x[1], x[2]);
  Element::Vector R;
  EXPECT_LT(Element(parameters(true)).evaluate(x, Element::State{}, R, nullptr), 0);
}

TEST(VmsLesElement, BackflowFaceJacobianMatchesFiniteDifferences)
{
  // A face with inflow at some points and outflow at others.
  const Element                 element(parameters(true));
  const std::array<unsigned, 3> face = {1, 2, 3};
  const std::array<double, 3>   n_area = {2e-6, 1e-6, -0.5e-6};
  Element::Vector               U{};
  for (unsigned int a = 0; a < 4; ++a)
    for (unsigned int c = 0; c < 3; ++c)
      U[4 * a + c] = (a == 1 ? -0.4 : 0.3) + 0.1 * c;
  Element::Vector R{}, Rp{}, Rm{};
  Element::Matrix K{};
  element.add_neumann_face(face, n_area, 100, 1, U, U, R, &K);
  double error = 0, scale = 0;
  for (unsigned int k = 0; k < Element::n_dofs; ++k)
  {
    const double h = 1e-7, saved = U[k];
    Rp.fill(0), Rm.fill(0);
    U[k] = saved + h;
    element.add_neumann_face(face, n_area, 100, 1, U, U, Rp, nullptr);
    U[k] = saved - h;
    element.add_neumann_face(face, n_area, 100, 1, U, U, Rm, nullptr);
    U[k] = saved;
    for (unsigned int i = 0; i < Element::n_dofs; ++i)
    {
      error = std::max(error, std::abs(K[i][k] - (Rp[i] - Rm[i]) / (2 * h)));
      scale = std::max(scale, std::abs(K[i][k]));
    }
  }
  EXPECT_LT(error, 1e-6 * scale);
  // The pressure load alone: ∫ p_N n N_b sums to p_N times the area normal.
  Element::Vector P{};
  element.add_neumann_face(face, n_area, 100, 1, Element::Vector{}, Element::Vector{}, P, nullptr);
  for (unsigned int c = 0; c < 3; ++c)
    EXPECT_NEAR(P[4 + c] + P[8 + c] + P[12 + c], 100 * n_area[c], 1e-15);
}

TEST(VmsLesElement, BackflowDissipatesAtInflowOnly)
{
  // -β ρ/2 min(u·n, 0) |u|² ≥ 0: the term adds energy dissipation at inflow and nothing at
  // outflow.
  const Element                 element(parameters(true));
  const std::array<unsigned, 3> face = {0, 1, 2};
  const std::array<double, 3>   n_area = {0, 0, 1e-6};
  for (const double uz : {-0.5, 0.5})
  {
    Element::Vector U{}, R{};
    for (unsigned int a = 0; a < 4; ++a)
      U[4 * a + 2] = uz;
    element.add_neumann_face(face, n_area, 0, 1, U, U, R, nullptr);
    double power = 0;
    for (unsigned int i = 0; i < Element::n_dofs; ++i)
      power += R[i] * U[i];
    if (uz < 0)
      EXPECT_NEAR(power, 0.5 * 1060 * 0.5 * 0.25 * 1e-6, 1e-12);
    else
      EXPECT_EQ(power, 0);
  }
}

TEST(VmsLesElement, SemiImplicitBackflowIsLinearInTheUnknown)
{
  // |w·n|₋ u with the advecting state w: the semi-implicit step stays one linear solve where
  // blood flows in through a section.
  const Element                 element(parameters(false));
  const std::array<unsigned, 3> face = {1, 2, 3};
  const std::array<double, 3>   n_area = {2e-6, 1e-6, -0.5e-6};
  Element::Vector               U{}, V{}, W{};
  for (unsigned int a = 0; a < 4; ++a)
    for (unsigned int c = 0; c < 3; ++c)
    {
      W[4 * a + c] = (a == 1 ? -0.4 : 0.3) + 0.1 * c;
      U[4 * a + c] = 0.2 - 0.3 * c;
      V[4 * a + c] = -0.5 + 0.2 * a;
    }
  Element::Vector R{}, RV{};
  Element::Matrix K{};
  element.add_neumann_face(face, n_area, 100, 1, U, W, R, &K);
  element.add_neumann_face(face, n_area, 100, 1, V, W, RV, nullptr);
  double error = 0, scale = 0;
  for (unsigned int i = 0; i < Element::n_dofs; ++i)
  {
    double predicted = R[i];
    for (unsigned int k = 0; k < Element::n_dofs; ++k)
      predicted += K[i][k] * (V[k] - U[k]);
    error = std::max(error, std::abs(predicted - RV[i]));
    scale = std::max(scale, std::abs(RV[i]));
  }
  EXPECT_GT(scale, 0);
  EXPECT_LT(error, 1e-12 * scale);
}
