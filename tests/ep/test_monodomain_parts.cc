#include "activation_map.h"
#include "conductivity_tensor.h"
#include "monodomain.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace heart::ep;

namespace
{
  const Conductivities sigma = {0.3, 0.1, 0.05};
  const Tensor<1, 3>   ex({1, 0, 0}), ey({0, 1, 0}), ez({0, 0, 1});

  Tensor<2, 3> matrix(double a, double b, double c, double d, double e, double f, double g, double h,
                      double i)
  {
    Tensor<2, 3> F;
    const double v[9] = {a, b, c, d, e, f, g, h, i};
    for (unsigned int r = 0; r < 3; ++r)
      for (unsigned int s = 0; s < 3; ++s)
        F[r][s] = v[3 * r + s];
    return F;
  }
} // namespace

TEST(ConductivityTensor, StretchAlongTheFibreKeepsTheFrameAndPullsBack)
{
  const Tensor<2, 3> F = matrix(2, 0, 0, 0, 1, 0, 0, 0, 1);
  const Tensor<2, 3> D = conductivity_tensor(sigma, F, ex, ey, ez);
  EXPECT_NEAR(D[0][0], 0.3, 1e-15);
  EXPECT_NEAR(D[1][1], 0.1, 1e-15);
  EXPECT_NEAR(D[2][2], 0.05, 1e-15);
  // J F^-1 D F^-T with J = 2, F^-1 = diag(1/2, 1, 1): diag(0.3/2, 2 * 0.1, 2 * 0.05).
  const Tensor<2, 3> G = reference_diffusion_tensor(sigma, F, ex, ey, ez);
  EXPECT_NEAR(G[0][0], 0.15, 1e-15);
  EXPECT_NEAR(G[1][1], 0.2, 1e-15);
  EXPECT_NEAR(G[2][2], 0.1, 1e-15);
  EXPECT_NEAR(G[0][1], 0.0, 1e-15);
}

TEST(ConductivityTensor, ShearTurnsTheSheetDirection)
{
  const double       g = 0.5;
  const Tensor<2, 3> F = matrix(1, g, 0, 0, 1, 0, 0, 0, 1); // F s0 = (g, 1, 0)
  const Tensor<2, 3> D = conductivity_tensor(sigma, F, ex, ey, ez);
  EXPECT_NEAR(D[0][0], 0.3 + 0.1 * g * g / (1 + g * g), 1e-15);
  EXPECT_NEAR(D[0][1], 0.1 * g / (1 + g * g), 1e-15);
  EXPECT_NEAR(D[1][1], 0.1 / (1 + g * g), 1e-15);
  EXPECT_NEAR(D[2][2], 0.05, 1e-15);
  // J = 1: the pulled-back tensor is F^-1 D F^-T, symmetric.
  const Tensor<2, 3> G = reference_diffusion_tensor(sigma, F, ex, ey, ez);
  EXPECT_NEAR(G[0][1], G[1][0], 1e-15);
}

TEST(ConductivityTensor, DirectionWeightsSumToThePulledBackTensor)
{
  // The assembly's form, sum_i w_i a_i (x) a_i, against J F^-1 D_m F^-T formed as tensors, for a
  // general F and a rotated orthonormal frame.
  const Tensor<2, 3> F = matrix(1.1, 0.2, -0.1, 0.05, 0.9, 0.3, -0.2, 0.1, 1.2);
  const double       c = std::cos(0.4), s = std::sin(0.4);
  const Tensor<1, 3> f0({c, s, 0}), s0({-s, c, 0}), n0({0, 0, 1});
  const auto         w = reference_direction_weights(sigma, F, f0, s0, n0);
  const Tensor<2, 3> sum = w[0] * dealii::outer_product(f0, f0) + w[1] * dealii::outer_product(s0, s0) +
                           w[2] * dealii::outer_product(n0, n0);
  const Tensor<2, 3> G = reference_diffusion_tensor(sigma, F, f0, s0, n0);
  EXPECT_LT((sum - G).norm(), 1e-14 * G.norm());
}

TEST(ActivationMap, LinearInterpolationOfTheCrossings)
{
  ActivationMap map(2, 0.0, -70.0);
  const double  v0[] = {-80, -80}, v1[] = {20, -60}, v2[] = {-10, -40}, v3[] = {10, -30}, v4[] = {-80, -30};
  map.update(0.0, 1.0, v0, v1); // node 0 crosses 0 mV upwards at 0.8
  map.update(1.0, 1.0, v1, v2); // a notch below 0 mV is not a repolarisation
  map.update(2.0, 1.0, v2, v3);
  map.update(3.0, 1.0, v3, v4); // node 0 falls through -70 mV at 3 + 80/90
  EXPECT_NEAR(map.activation_times()[0], 0.8, 1e-15);
  EXPECT_NEAR(map.repolarisation_times()[0], 3 + 80.0 / 90, 1e-15);
  EXPECT_TRUE(std::isinf(map.activation_times()[1]));
  EXPECT_TRUE(std::isinf(map.repolarisation_times()[1]));
}

TEST(Stimulus, GaussianShapeAndRepetition)
{
  Stimulus s;
  s.shape    = Stimulus::Shape::gaussian;
  s.points   = {Point<3>(0, 0, 0), Point<3>(1, 0, 0)};
  s.radius   = 0.5;
  s.start    = 0.1;
  s.duration = 0.002;
  s.period   = 0.8;
  EXPECT_NEAR(s.shape_at(Point<3>(0, 0, 0)), 1 + std::exp(-4.0), 1e-15);
  EXPECT_NEAR(s.shape_at(Point<3>(0.5, 0, 0)), 2 * std::exp(-1.0), 1e-15);
  EXPECT_FALSE(s.on(0.05));
  EXPECT_TRUE(s.on(0.101));
  EXPECT_FALSE(s.on(0.103));
  EXPECT_TRUE(s.on(0.901));
  s.period = 0;
  EXPECT_FALSE(s.on(0.901));
}
