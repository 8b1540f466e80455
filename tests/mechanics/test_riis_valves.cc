// The RIIS valves' pieces without a mesh solver: the opening coefficient of the reference
// paper's appendix D (its ramp, the opening and closing by the sign of the pressure jump, a
// reversal mid-transition, a held valve, a timed valve's clock), the smoothed delta (unit integral), and the band
// quadrature of the resistive term, whose integral over a slab of tetrahedra coarser than the
// valve's thickness must give R/ε times the area the valve cuts.

#include "riis_valve.h"
#include "valve_kinematics.h"
#include "valve_parameters.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace heart;
using namespace heart::mechanics;

TEST(ValveKinematics, TheRampOfThePaperGoesFromZeroToOneMonotonically)
{
  const double duration = 0.01, chi = -3;
  EXPECT_EQ(ValveKinematics::ramp(-1e-3, duration, chi), 0);
  EXPECT_EQ(ValveKinematics::ramp(0, duration, chi), 0);
  EXPECT_NEAR(ValveKinematics::ramp(duration * (1 - 1e-12), duration, chi), 1, 1e-9);
  EXPECT_EQ(ValveKinematics::ramp(2 * duration, duration, chi), 1);
  double last = 0;
  for (int i = 1; i <= 100; ++i)
  {
    const double s = ValveKinematics::ramp(duration * i / 100, duration, chi);
    EXPECT_GT(s, last);
    last = s;
  }
  // χ = -3 opens slowly first: (1 - e^(3/2)) / (1 - e^3) = 0.182 at half time, c = 0.077.
  const double x = (1 - std::exp(1.5)) / (1 - std::exp(3.0));
  EXPECT_NEAR(ValveKinematics::ramp(duration / 2, duration, chi), 0.5 * (1 - std::cos(M_PI * x)), 1e-14);
}

TEST(ValveKinematics, OpensOnAFavourableJumpClosesOnAReversedOneAndReversesFromWhereItIs)
{
  ValveKinematics valve({0.01, 0.03, -3}, false);
  EXPECT_FALSE(valve.update(0.000, -5).has_value()) << "closed and the jump is adverse: nothing";
  const auto opens = valve.update(0.001, 2);
  ASSERT_TRUE(opens.has_value());
  EXPECT_TRUE(opens->opens);
  EXPECT_EQ(opens->t, 0.001);
  EXPECT_FALSE(valve.update(0.002, 3).has_value()) << "already opening";
  EXPECT_EQ(valve.opening(0.001), 0);
  EXPECT_NEAR(valve.opening(0.011), 1, 1e-12);
  EXPECT_EQ(valve.opening(0.5), 1);
  const auto closes = valve.update(0.5, -1);
  ASSERT_TRUE(closes.has_value());
  EXPECT_FALSE(closes->opens);
  EXPECT_EQ(valve.opening(0.53), 0);
  // Reversed while opening: the closing starts from the c reached, with no jump in c.
  ValveKinematics reversing({0.01, 0.03, -3}, false);
  reversing.update(0, 1);
  const double c = reversing.opening(0.006);
  EXPECT_GT(c, 0.1);
  EXPECT_LT(c, 0.9);
  ASSERT_TRUE(reversing.update(0.006, -1).has_value());
  EXPECT_NEAR(reversing.opening(0.006), c, 1e-15);
  EXPECT_LT(reversing.opening(0.01), c);
  // A held valve ignores the pressures.
  ValveKinematics held({0.01, 0.03, -3}, false);
  held.hold(true);
  EXPECT_FALSE(held.update(0.1, -100).has_value());
  EXPECT_EQ(held.opening(0.1), 1);
}

TEST(ValveTiming, AskedOpenFromItsOpeningToItsClosingTimeInEveryPeriod)
{
  const ValveParameters::Timing av{0.04, 0.35};
  // 1e-9 s from the switching times: t mod the period is exact only to round-off.
  for (const double beat : {0.0, 0.8, 1.6})
  {
    EXPECT_FALSE(av.open_at(beat + 0.04 - 1e-9, 0.8)) << beat;
    EXPECT_TRUE(av.open_at(beat + 0.04 + 1e-9, 0.8)) << beat;
    EXPECT_TRUE(av.open_at(beat + 0.35 - 1e-9, 0.8)) << beat;
    EXPECT_FALSE(av.open_at(beat + 0.35 + 1e-9, 0.8)) << beat;
    EXPECT_FALSE(av.open_at(beat + 0.79, 0.8)) << beat;
  }
  // Without a period the times are absolute: once closed, it stays closed.
  EXPECT_TRUE(av.open_at(0.2, 0));
  EXPECT_FALSE(av.open_at(1.0, 0));
  // The clock drives the same kinematics as the pressure jump: the paper's ramp from the asked time.
  ValveKinematics valve({0.01, 0.08, -3}, false);
  double          c_end_of_opening = 0;
  for (double t = 0; t < 0.5; t += 1e-3)
  {
    valve.update(t, av.open_at(t, 0.8) ? 1 : -1);
    if (std::abs(t - 0.05) < 1e-9)
      c_end_of_opening = valve.opening(t);
  }
  EXPECT_NEAR(c_end_of_opening, 1, 1e-12);
  EXPECT_NEAR(valve.opening(0.35 + 0.04), 1 - ValveKinematics::ramp(0.04, 0.08, -3), 1e-12);
  EXPECT_EQ(valve.opening(0.45), 0);
}

TEST(RiisValve, TheSmoothedDeltaHasUnitIntegralAndTheBandWidthOfItsThickness)
{
  const double eps = 0.75e-3;
  double       integral = 0;
  const int    n        = 20000;
  for (int i = 0; i < n; ++i)
  {
    const double y = -2 * eps + 4 * eps * (i + 0.5) / n;
    integral += RiisValve::delta(y, eps) * 4 * eps / n;
  }
  EXPECT_NEAR(integral, 1, 1e-8);
  EXPECT_EQ(RiisValve::delta(eps, eps), 0);
  EXPECT_NEAR(RiisValve::delta(0, eps), 1 / eps, 1e-9 / eps);
}

namespace
{
  /// A square of side 2 L in the plane z = z0, two triangles.
  CaseValve plane(double L, double z0)
  {
    CaseValve v;
    v.name            = "plane";
    v.closed.vertices = {{-L, -L, z0}, {L, -L, z0}, {L, L, z0}, {-L, L, z0}};
    v.closed.triangles = {{0, 1, 2}, {0, 2, 3}};
    v.opening.assign(4, Point3{0, 0, 0});
    return v;
  }

  /// ∫ over the tetrahedra of a block of n × n × m cubes of size h (6 Kuhn tetrahedra each) of
  /// the resistive weight, Σ_ab M_ab = ∫ (R/ε) δ_ε(φ) dx (the N_a sum to 1); and the cells touched.
  /// With an opening rate, `forcing` gets Σ_a F_a = ∫ (R/ε) δ_ε(φ) u_Γ dx.
  std::pair<double, unsigned int> band_integral(const RiisValve &valve, double h, int n, int m, double z_low,
                                                double opening_rate = 0, std::array<double, 3> *forcing = nullptr)
  {
    const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    double       total = 0;
    unsigned int cells = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < m; ++k)
          for (const auto &order : perm)
          {
            // The Kuhn simplex: from the cube's corner, one unit step per axis in `order`.
            RiisValve::Vertices x;
            std::array<double, 3> corner{i * h, j * h, z_low + k * h};
            x[0] = corner;
            for (int s = 0; s < 3; ++s)
            {
              corner[order[s]] += h;
              x[s + 1] = corner;
            }
            std::array<double, 16> M{};
            std::array<double, 12> F{};
            if (valve.add_cell_matrix(x, M, opening_rate, &F))
            {
              ++cells;
              for (unsigned int a = 0; forcing && a < 4; ++a)
                for (unsigned int c = 0; c < 3; ++c)
                  (*forcing)[c] += F[3 * a + c];
              for (unsigned int a = 0; a < 4; ++a)
                for (unsigned int b = 0; b < 4; ++b)
                {
                  total += M[4 * a + b];
                  EXPECT_NEAR(M[4 * a + b], M[4 * b + a], 1e-12 * std::abs(M[0]) + 1e-300);
                }
            }
          }
    return {total, cells};
  }
} // namespace

TEST(RiisValve, TheBandQuadratureOfCellsCoarserThanTheValveGivesTheResistanceTimesTheArea)
{
  // Cubes of 2 mm, a valve of half-thickness 0.75 mm at z = 0.3 mm, not aligned with the mesh
  // (measured: 5e-5 off).
  RiisValve::Parameters p;
  const double          h = 2e-3, side = 8e-3;
  RiisValve             valve(plane(0.1, 0.3e-3), p);
  const auto [total, cells] = band_integral(valve, h, 4, 6, -6e-3);
  const double expected     = p.resistance / p.half_thickness * side * side;
  EXPECT_NEAR(total / expected, 1, 1e-3) << "measured " << total / expected;
  // At most the two layers of cubes the band reaches (|z - z0| < ε), not the other four.
  EXPECT_LE(cells, 2u * 4 * 4 * 6);
  // Moved by its opening displacement out of the block: no cell is touched.
  CaseValve away     = plane(0.1, 0.3e-3);
  away.opening.assign(4, Point3{0, 0, 0.05});
  RiisValve moved(away, p);
  EXPECT_NEAR(moved.distance_to(1, {}), 0.05, 1e-15) << "the opening moves every vertex by 5 cm";
  EXPECT_NEAR(moved.distance_to(0, {Point3{0, 0, 1e-3}, Point3{0, 0, 0}, Point3{0, 0, 0}, Point3{0, 0, 0}}), 1e-3, 1e-15);
  moved.move(1, {});
  EXPECT_EQ(moved.distance_to(1, {}), 0);
  EXPECT_EQ(band_integral(moved, h, 4, 6, -6e-3).second, 0u);
}

TEST(RiisValve, TheValveVelocityTermIsTheResistanceTimesTheAreaTimesTheVelocity)
{
  // The whole plane opens along z by 2 mm: at ċ = 50 /s, u_Γ = (0, 0, 0.1) m/s everywhere.
  RiisValve::Parameters p;
  CaseValve             lifting = plane(0.1, 0.3e-3);
  lifting.opening.assign(4, Point3{0, 0, 2e-3});
  RiisValve             valve(lifting, p);
  std::array<double, 3> forcing{};
  const auto [total, cells] = band_integral(valve, 2e-3, 4, 6, -6e-3, 50, &forcing);
  EXPECT_GT(cells, 0u);
  EXPECT_NEAR(forcing[2] / (0.1 * total), 1, 1e-12) << "u_Γ is uniform: F = u_Γ Σ M";
  EXPECT_EQ(forcing[0], 0);
  EXPECT_EQ(forcing[1], 0);
}
