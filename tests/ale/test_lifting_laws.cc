// The lifting laws of ale_solver against finite differences of their own residuals, and the
// properties the models must have: the paper's quality is 1 for a regular cell and invariant
// under vertex order, rotation and scale; the nonlinear lifting is stress-free under rigid
// motion and linearises to (2/q) ε at rest; the harmonic lifting annihilates translations; the
// linear elastic lifting annihilates rigid motion, gives Hooke's stress for a uniform strain and,
// at ν = 0, is the nonlinear lifting's tangent at rest times q.

#include "lifting_laws.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace heart::ale;

namespace
{
  std::array<Tensor<1, 3>, 4> skewed()
  {
    // A few mm, not aligned with the axes, positively oriented.
    std::array<Tensor<1, 3>, 4> x;
    const double                v[4][3] = {{0, 0, 0}, {2.1e-3, 0.3e-3, -0.2e-3}, {0.4e-3, 1.8e-3, 0.3e-3}, {0.2e-3, 0.5e-3, 2.4e-3}};
    for (unsigned int a = 0; a < 4; ++a)
      for (unsigned int c = 0; c < 3; ++c)
        x[a][c] = v[a][c];
    return x;
  }

  std::array<Tensor<1, 3>, 4> regular(double edge)
  {
    std::array<Tensor<1, 3>, 4> x;
    const double                v[4][3] = {{0, 0, 0}, {1, 0, 0}, {0.5, std::sqrt(3.0) / 2, 0}, {0.5, std::sqrt(3.0) / 6, std::sqrt(2.0 / 3)}};
    for (unsigned int a = 0; a < 4; ++a)
      for (unsigned int c = 0; c < 3; ++c)
        x[a][c] = edge * v[a][c];
    return x;
  }

  std::array<double, 12> random_displacement(std::mt19937 &rng, double size)
  {
    std::uniform_real_distribution<double> u(-size, size);
    std::array<double, 12>                 d;
    for (double &v : d)
      v = u(rng);
    return d;
  }

  Tensor<2, 3> rotation(double angle)
  {
    // About the axis (1, 2, 2) / 3 (Rodrigues).
    const double n[3] = {1.0 / 3, 2.0 / 3, 2.0 / 3}, c = std::cos(angle), s = std::sin(angle);
    Tensor<2, 3> R;
    for (unsigned int i = 0; i < 3; ++i)
      for (unsigned int j = 0; j < 3; ++j)
        R[i][j] = (i == j ? c : 0.0) + (1 - c) * n[i] * n[j];
    R[0][1] -= s * n[2], R[1][0] += s * n[2], R[0][2] += s * n[1];
    R[2][0] -= s * n[1], R[1][2] -= s * n[0], R[2][1] += s * n[0];
    return R;
  }
} // namespace

TEST(LiftingQuality, OneForARegularCellAndInvariantUnderOrderRotationAndScale)
{
  const LiftingCell regular_cell(regular(3e-3));
  EXPECT_NEAR(quality(dealii::unit_symmetric_tensor<3>(), regular_cell), 1, 1e-12);
  const auto        x = skewed();
  const LiftingCell cell(x);
  const double      q = quality(dealii::unit_symmetric_tensor<3>(), cell);
  EXPECT_GT(q, 1.05);
  // An even permutation keeps the orientation; rotated and scaled copies are the same shape.
  const std::array<Tensor<1, 3>, 4> order = {{x[1], x[2], x[0], x[3]}};
  const LiftingCell                 permuted(order);
  EXPECT_NEAR(quality(dealii::unit_symmetric_tensor<3>(), permuted), q, 1e-12 * q);
  std::array<Tensor<1, 3>, 4> moved;
  for (unsigned int a = 0; a < 4; ++a)
    moved[a] = 7.5 * (rotation(0.9) * x[a]);
  EXPECT_NEAR(quality(dealii::unit_symmetric_tensor<3>(), LiftingCell(moved)), q, 1e-12 * q);
  // The same shape reached by a deformation of the regular cell: q of F on the regular cell.
  Tensor<2, 3> F;
  for (unsigned int r = 0; r < 3; ++r)
    for (unsigned int c = 0; c < 3; ++c)
      F[r][c] = (r == c ? 1.0 : 0.0) + (r == 0 && c == 2 ? 2.0 : 0.0);
  EXPECT_GT(quality(F, regular_cell), 1.5) << "a sheared cell has a worse quality";
}

TEST(QualityWeightedLifting, QualityDerivativeMatchesFiniteDifferences)
{
  std::mt19937      rng(3);
  const LiftingCell cell(skewed());
  for (int trial = 0; trial < 5; ++trial)
  {
    const auto         d = random_displacement(rng, 4e-4);
    const Tensor<2, 3> F = cell.deformation_gradient(d.data());
    const Tensor<2, 3> Q = QualityWeightedLifting::quality_derivative(F, cell);
    for (unsigned int i = 0; i < 3; ++i)
      for (unsigned int j = 0; j < 3; ++j)
      {
        const double h  = 1e-6;
        Tensor<2, 3> Fp = F, Fm = F;
        Fp[i][j] += h;
        Fm[i][j] -= h;
        EXPECT_NEAR(Q[i][j], (quality(Fp, cell) - quality(Fm, cell)) / (2 * h), 1e-6 * Q.norm());
      }
  }
}

TEST(QualityWeightedLifting, JacobianMatchesFiniteDifferences)
{
  std::mt19937      rng(5);
  const LiftingCell cell(skewed());
  for (int trial = 0; trial < 5; ++trial)
  {
    // Displacements of up to a fifth of the cell size: a strongly deformed cell.
    auto       d = random_displacement(rng, 4e-4);
    CellSystem s, plus, minus;
    ASSERT_TRUE(QualityWeightedLifting::evaluate(cell, d.data(), s));
    double error = 0, scale = 0;
    for (unsigned int k = 0; k < 12; ++k)
    {
      const double h = 1e-9, saved = d[k];
      d[k] = saved + h;
      ASSERT_TRUE(QualityWeightedLifting::evaluate(cell, d.data(), plus));
      d[k] = saved - h;
      ASSERT_TRUE(QualityWeightedLifting::evaluate(cell, d.data(), minus));
      d[k] = saved;
      for (unsigned int r = 0; r < 12; ++r)
      {
        error = std::max(error, std::abs(s.K[12 * r + k] - (plus.R[r] - minus.R[r]) / (2 * h)));
        scale = std::max(scale, std::abs(s.K[12 * r + k]));
      }
    }
    EXPECT_LT(error, 1e-6 * scale) << "trial " << trial;
  }
}

TEST(QualityWeightedLifting, StressFreeUnderRigidMotionAndLinearElasticAtRest)
{
  const auto        x = skewed();
  const LiftingCell cell(x);
  // A rigid rotation and translation: F = R, B = I, P = 0.
  const Tensor<2, 3>     R = rotation(0.7);
  std::array<double, 12> d;
  for (unsigned int a = 0; a < 4; ++a)
  {
    const Tensor<1, 3> moved = R * x[a];
    for (unsigned int i = 0; i < 3; ++i)
      d[3 * a + i] = moved[i] - x[a][i] + 1e-3 * (i + 1);
  }
  CellSystem s;
  ASSERT_TRUE(QualityWeightedLifting::evaluate(cell, d.data(), s));
  for (const double r : s.R)
    EXPECT_NEAR(r, 0, 1e-12 * cell.volume / 1e-3);
  // At rest the tangent is V/q (δ_ij ∇N_a·∇N_b + ∂_j N_a ∂_i N_b): μ = 1/q, λ = 0.
  d.fill(0);
  ASSERT_TRUE(QualityWeightedLifting::evaluate(cell, d.data(), s));
  const double q = quality(dealii::unit_symmetric_tensor<3>(), cell);
  for (unsigned int a = 0; a < 4; ++a)
    for (unsigned int i = 0; i < 3; ++i)
      for (unsigned int b = 0; b < 4; ++b)
        for (unsigned int j = 0; j < 3; ++j)
        {
          const double expected = cell.volume / q *
                                  ((i == j ? cell.gradients[a] * cell.gradients[b] : 0.0) +
                                   cell.gradients[a][j] * cell.gradients[b][i]);
          EXPECT_NEAR(s.K[12 * (3 * a + i) + 3 * b + j], expected, 1e-10 * std::abs(s.K[0]));
        }
}

TEST(QualityWeightedLifting, InvertedCellIsReported)
{
  const LiftingCell      cell(skewed());
  std::array<double, 12> d{};
  d[3 * 3 + 2] = -5e-3; // vertex 3 through the opposite face
  CellSystem s;
  EXPECT_FALSE(QualityWeightedLifting::evaluate(cell, d.data(), s));
}

TEST(HarmonicLifting, SymmetricTranslationFreeAndStiffenedWhereSmall)
{
  const LiftingCell      cell(skewed()), small(regular(0.5e-3)), large(regular(2e-3));
  const HarmonicLifting  plain(VolumeStiffening{0, 1e-9}), stiffened(VolumeStiffening{1, 1e-9});
  std::array<double, 12> d;
  for (unsigned int a = 0; a < 4; ++a)
    for (unsigned int i = 0; i < 3; ++i)
      d[3 * a + i] = 1e-3 * (i + 1); // a translation
  CellSystem s;
  ASSERT_TRUE(plain.evaluate(cell, d.data(), s));
  for (unsigned int r = 0; r < 12; ++r)
  {
    EXPECT_NEAR(s.R[r], 0, 1e-15);
    for (unsigned int c = 0; c < 12; ++c)
      EXPECT_NEAR(s.K[12 * r + c], s.K[12 * c + r], 1e-12 * std::abs(s.K[0]));
  }
  // Plain: K scales with the cell size (V |∇N|² ∝ h); with χ = 1 the small cell is the stiffer.
  CellSystem ks, kl;
  ASSERT_TRUE(plain.evaluate(small, d.data(), ks));
  ASSERT_TRUE(plain.evaluate(large, d.data(), kl));
  EXPECT_NEAR(kl.K[0] / ks.K[0], 4, 1e-9);
  ASSERT_TRUE(stiffened.evaluate(small, d.data(), ks));
  ASSERT_TRUE(stiffened.evaluate(large, d.data(), kl));
  EXPECT_NEAR(kl.K[0] / ks.K[0], 4.0 / 64, 1e-9);
}

TEST(LinearElasticLifting, RigidMotionFreeHookeUnderUniformStrainAndTheNonlinearTangentAtRest)
{
  const auto                 x = skewed();
  const LiftingCell          cell(x);
  const double               nu = 0.3, lambda = 2 * nu / (1 - 2 * nu);
  const LinearElasticLifting law(VolumeStiffening{0, 1}, nu);
  // A translation plus an infinitesimal rotation d = c + W x (W skew): no stress.
  const double           w[3] = {0.3, -0.2, 0.5};
  std::array<double, 12> d;
  for (unsigned int a = 0; a < 4; ++a)
  {
    const double r[3] = {w[1] * x[a][2] - w[2] * x[a][1], w[2] * x[a][0] - w[0] * x[a][2], w[0] * x[a][1] - w[1] * x[a][0]};
    for (unsigned int i = 0; i < 3; ++i)
      d[3 * a + i] = 1e-3 * (i + 1) + r[i];
  }
  CellSystem s;
  ASSERT_TRUE(law.evaluate(cell, d.data(), s));
  for (unsigned int r = 0; r < 12; ++r)
  {
    EXPECT_NEAR(s.R[r], 0, 1e-14);
    for (unsigned int c = 0; c < 12; ++c)
      EXPECT_NEAR(s.K[12 * r + c], s.K[12 * c + r], 1e-12 * std::abs(s.K[0]));
  }
  // d = E x with E symmetric: σ = 2 E + λ tr E I, R_(a,i) = V (σ ∇N_a)_i.
  const double E[3][3] = {{1e-2, 3e-3, -2e-3}, {3e-3, -4e-3, 5e-3}, {-2e-3, 5e-3, 7e-3}};
  for (unsigned int a = 0; a < 4; ++a)
    for (unsigned int i = 0; i < 3; ++i)
      d[3 * a + i] = E[i][0] * x[a][0] + E[i][1] * x[a][1] + E[i][2] * x[a][2];
  ASSERT_TRUE(law.evaluate(cell, d.data(), s));
  const double trace = E[0][0] + E[1][1] + E[2][2];
  for (unsigned int a = 0; a < 4; ++a)
    for (unsigned int i = 0; i < 3; ++i)
    {
      double expected = 0;
      for (unsigned int k = 0; k < 3; ++k)
        expected += (2 * E[i][k] + (i == k ? lambda * trace : 0.0)) * cell.gradients[a][k];
      EXPECT_NEAR(s.R[3 * a + i], cell.volume * expected, 1e-10 * cell.volume * 1e-2 / 1e-3);
    }
  // ν = 0 is the nonlinear lifting's tangent at rest, (2/q) ε, times q.
  CellSystem elastic, nonlinear;
  d.fill(0);
  ASSERT_TRUE(LinearElasticLifting(VolumeStiffening{0, 1}, 0).evaluate(cell, d.data(), elastic));
  ASSERT_TRUE(QualityWeightedLifting::evaluate(cell, d.data(), nonlinear));
  const double q = quality(dealii::unit_symmetric_tensor<3>(), cell);
  for (unsigned int r = 0; r < 144; ++r)
    EXPECT_NEAR(elastic.K[r], q * nonlinear.K[r], 1e-10 * std::abs(elastic.K[0]));
}
