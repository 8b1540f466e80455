// Every constitutive law against its own energy: P = ∂W/∂F and the tangent ∂P/∂F by central
// finite differences, objectivity, and a stress-free reference state.

#include "material_laws.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

using namespace heart::mechanics;

namespace
{
  Frame rotated_frame()
  {
    // An orthonormal frame not aligned with the axes.
    Tensor<1, 3> f({1, 2, 2}), s({2, 1, -2});
    f /= f.norm();
    s /= s.norm();
    return {f, s, dealii::cross_product_3d(f, s)};
  }

  Tensor<2, 3> random_deformation(std::mt19937 &rng, double amplitude)
  {
    std::uniform_real_distribution<double> u(-amplitude, amplitude);
    Tensor<2, 3>                           F = dealii::unit_symmetric_tensor<3>();
    for (unsigned int i = 0; i < 3; ++i)
      for (unsigned int j = 0; j < 3; ++j)
        F[i][j] += u(rng);
    return F;
  }

  Tensor<2, 3> first_piola(const StressResponse &r, const Tensor<2, 3> &F) { return F * Tensor<2, 3>(r.S); }

  /// ∂P_ij/∂F_kl = δ_ik S_jl + F_im ℂ_mjnl F_kn.
  double tangent(const StressResponse &r, const Tensor<2, 3> &F, unsigned i, unsigned j, unsigned k, unsigned l)
  {
    double a = i == k ? r.S[j][l] : 0;
    for (unsigned int m = 0; m < 3; ++m)
      for (unsigned int n = 0; n < 3; ++n)
        a += F[i][m] * r.C[m][j][n][l] * F[k][n];
    return a;
  }

  struct Law
  {
    const char                  *name;
    std::shared_ptr<MaterialLaw> law;
  };

  std::vector<Law> laws()
  {
    // The reference paper's table (appendix, solid mechanics): Guccione c, a_ij, κ = 5e4 Pa;
    // neo-Hookean with κ = 1e6 Pa.
    return {{"Guccione", std::make_shared<Guccione>(Guccione::Parameters{880, 8, 6, 3, 12, 3, 3, 5e4})},
            {"Land Guccione", std::make_shared<Guccione>(Guccione::Parameters{2000, 8, 2, 2, 4, 4, 2, 1e5})},
            {"neo-Hookean", std::make_shared<NeoHookean>(1e4, 1e6)}};
  }
} // namespace

TEST(MaterialLaws, StressIsTheDerivativeOfTheEnergy)
{
  std::mt19937 rng(7);
  const Frame  frame = rotated_frame();
  for (const Law &l : laws())
    for (int sample = 0; sample < 5; ++sample)
    {
      const Tensor<2, 3> F = random_deformation(rng, 0.15);
      StressResponse     r;
      l.law->evaluate(F, frame, true, r);
      const Tensor<2, 3> P = first_piola(r, F);
      const double       h = 1e-6;
      for (unsigned int i = 0; i < 3; ++i)
        for (unsigned int j = 0; j < 3; ++j)
        {
          Tensor<2, 3> Fp = F, Fm = F;
          Fp[i][j] += h;
          Fm[i][j] -= h;
          const double fd = (l.law->energy(Fp, frame) - l.law->energy(Fm, frame)) / (2 * h);
          EXPECT_NEAR(P[i][j], fd, 1e-6 * (1 + P.norm())) << l.name << " P_" << i << j;
        }
    }
}

TEST(MaterialLaws, TangentIsTheDerivativeOfTheStress)
{
  std::mt19937 rng(11);
  const Frame  frame = rotated_frame();
  for (const Law &l : laws())
    for (int sample = 0; sample < 5; ++sample)
    {
      const Tensor<2, 3> F = random_deformation(rng, 0.15);
      StressResponse     r;
      l.law->evaluate(F, frame, true, r);
      double worst = 0, scale = 0;
      for (unsigned int k = 0; k < 3; ++k)
        for (unsigned int m = 0; m < 3; ++m)
        {
          const double   h  = 1e-6;
          Tensor<2, 3>   Fp = F, Fm = F;
          StressResponse rp, rm;
          Fp[k][m] += h;
          Fm[k][m] -= h;
          l.law->evaluate(Fp, frame, true, rp);
          l.law->evaluate(Fm, frame, true, rm);
          const Tensor<2, 3> dP = (first_piola(rp, Fp) - first_piola(rm, Fm)) / (2 * h);
          for (unsigned int i = 0; i < 3; ++i)
            for (unsigned int j = 0; j < 3; ++j)
            {
              worst = std::max(worst, std::abs(dP[i][j] - tangent(r, F, i, j, k, m)));
              scale = std::max(scale, std::abs(dP[i][j]));
            }
        }
      EXPECT_LT(worst, 1e-6 * scale) << l.name;
    }
}

TEST(MaterialLaws, ObjectiveAndStressFreeAtTheReference)
{
  std::mt19937       rng(3);
  const Frame        frame = rotated_frame();
  const double       angle = 0.7;
  const Tensor<1, 3> axis  = Tensor<1, 3>({1, -1, 2}) / std::sqrt(6.0);
  // Rodrigues' rotation matrix about `axis`.
  Tensor<2, 3> Q = std::cos(angle) * Tensor<2, 3>(dealii::unit_symmetric_tensor<3>()) +
                   (1 - std::cos(angle)) * dealii::outer_product(axis, axis);
  const Tensor<2, 3> K({{0, -axis[2], axis[1]}, {axis[2], 0, -axis[0]}, {-axis[1], axis[0], 0}});
  Q += std::sin(angle) * K;
  for (const Law &l : laws())
  {
    const Tensor<2, 3> F = random_deformation(rng, 0.2);
    StressResponse     a, b, zero;
    l.law->evaluate(F, frame, true, a);
    l.law->evaluate(Q * F, frame, true, b);
    EXPECT_NEAR(l.law->energy(Q * F, frame), l.law->energy(F, frame), 1e-9 * std::abs(l.law->energy(F, frame))) << l.name;
    EXPECT_LT((a.S - b.S).norm(), 1e-9 * a.S.norm()) << l.name;
    EXPECT_LT((a.C - b.C).norm(), 1e-9 * a.C.norm()) << l.name;
    l.law->evaluate(dealii::unit_symmetric_tensor<3>(), frame, true, zero);
    EXPECT_LT(zero.S.norm(), 1e-9) << l.name << ": stress at F = I";
    EXPECT_NEAR(l.law->energy(dealii::unit_symmetric_tensor<3>(), frame), 0, 1e-12) << l.name;
  }
}

TEST(MaterialLaws, ActiveStressTangentAndBlend)
{
  std::mt19937       rng(5);
  const Frame        frame = rotated_frame();
  const Tensor<2, 3> F     = random_deformation(rng, 0.15);
  // The normalised active stress P = T F f0⊗f0 / sqrt(I4f) has the tangent add_active_stress
  // gives, also with the stabilisation's stiffness term (K_act = 2 MPa about λ_ref = 0.95).
  for (const double K_act : {0.0, 2e6})
  {
    StressResponse r{};
    add_active_stress(F, frame.f, 5e4, true, true, r, K_act, 0.95);
    for (unsigned int k = 0; k < 3; ++k)
      for (unsigned int m = 0; m < 3; ++m)
      {
        const double   h  = 1e-6;
        Tensor<2, 3>   Fp = F, Fm = F;
        StressResponse rp{}, rm{};
        Fp[k][m] += h;
        Fm[k][m] -= h;
        add_active_stress(Fp, frame.f, 5e4, true, true, rp, K_act, 0.95);
        add_active_stress(Fm, frame.f, 5e4, true, true, rm, K_act, 0.95);
        const Tensor<2, 3> dP = (first_piola(rp, Fp) - first_piola(rm, Fm)) / (2 * h);
        for (unsigned int i = 0; i < 3; ++i)
          for (unsigned int j = 0; j < 3; ++j)
            EXPECT_NEAR(dP[i][j], tangent(r, F, i, j, k, m), 1e-6 * (5e4 + K_act)) << K_act;
      }
    // The traction along the deformed fibre is the (stabilised) tension itself.
    EXPECT_NEAR((first_piola(r, F) * frame.f).norm(), 5e4 + K_act * ((F * frame.f).norm() - 0.95), 1e-9 * (5e4 + K_act));
  }
  StressResponse r{};
  add_active_stress(F, frame.f, 5e4, true, true, r);
  // |P_act F^-T... | : the active traction along the deformed fibre is T |F f0| / sqrt(I4f) = T.
  const Tensor<2, 3> P = first_piola(r, F);
  EXPECT_NEAR((P * frame.f).norm(), 5e4, 1e-9 * 5e4);
  // The blend is exactly the convex combination, and each end is the pure law.
  const auto         all = laws();
  const BlendedLaw   blend(*all[0].law, *all[2].law);
  StressResponse     g, n, b;
  all[0].law->evaluate(F, frame, true, g);
  all[2].law->evaluate(F, frame, true, n);
  blend.evaluate(F, frame, 0.3, true, b);
  EXPECT_LT((b.S - (0.3 * g.S + 0.7 * n.S)).norm(), 1e-12 * g.S.norm());
  EXPECT_NEAR(blend.energy(F, frame, 0.3), 0.3 * all[0].law->energy(F, frame) + 0.7 * all[2].law->energy(F, frame), 1e-9);
  blend.evaluate(F, frame, 1.0, true, b);
  EXPECT_EQ((b.S - g.S).norm(), 0);
}

TEST(MaterialLaws, AResidualAloneGivesTheSameStress)
{
  // Without the tangent only ℂ is skipped: S must be the same to the last bit, in every law,
  // the blend and the (stabilised) active stress, or Newton's residual would depend on whether
  // its tangent is assembled.
  std::mt19937       rng(13);
  const Frame        frame = rotated_frame();
  const auto         all   = laws();
  const BlendedLaw   blend(*all[0].law, *all[2].law);
  for (int sample = 0; sample < 5; ++sample)
  {
    const Tensor<2, 3> F = random_deformation(rng, 0.15);
    for (const Law &l : all)
    {
      StressResponse full, alone;
      l.law->evaluate(F, frame, true, full);
      l.law->evaluate(F, frame, false, alone);
      EXPECT_EQ((full.S - alone.S).norm(), 0) << l.name;
    }
    StressResponse full, alone;
    blend.evaluate(F, frame, 0.3, true, full);
    blend.evaluate(F, frame, 0.3, false, alone);
    add_active_stress(F, frame.f, 5e4, true, true, full, 2e6, 0.95);
    add_active_stress(F, frame.f, 5e4, true, false, alone, 2e6, 0.95);
    EXPECT_EQ((full.S - alone.S).norm(), 0) << "blend and active stress";
    EXPECT_GT(full.S.norm(), 0);
  }
}
