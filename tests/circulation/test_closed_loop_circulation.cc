#include "closed_loop_circulation.h"
#include "elastance_chamber.h"
#include "runge_kutta4.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>

using namespace heart::circulation;

namespace
{
  /// Integrates from t0 (initial state, or `start`) to t1 and returns the final state;
  /// tracks the extreme total blood volumes on the way.
  State integrate(const ClosedLoopCirculation &model, double dt, double t0, double t1,
                  std::optional<State> start = std::nullopt, double *V_min = nullptr,
                  double *V_max = nullptr)
  {
    State       c       = start ? *start : model.initial_state();
    const auto  rhs     = [&](double t, const State &y, State &d) { model.rhs(t, y, d); };
    const long  n_steps = std::lround((t1 - t0) / dt);
    double      lo = model.total_blood_volume(c), hi = lo;
    for (long n = 0; n < n_steps; ++n)
      {
        runge_kutta4_step(rhs, t0 + n * dt, dt, c);
        const double V = model.total_blood_volume(c);
        lo             = std::min(lo, V);
        hi             = std::max(hi, V);
      }
    if (V_min)
      *V_min = lo;
    if (V_max)
      *V_max = hi;
    return c;
  }

  double max_relative_difference(const State &a, const State &b)
  {
    double d = 0;
    for (unsigned int i = 0; i < n_states; ++i)
      d = std::max(d, std::abs(a[i] - b[i]) / std::max(std::abs(b[i]), 1.0));
    return d;
  }
} // namespace

TEST(RungeKutta4, FourthOrderOnLinearDecay)
{
  // y' = -2 y, y(0) = 1: exact y(1) = exp(-2).
  std::vector<double> errors;
  for (const int n : {10, 20, 40})
    {
      std::array<double, 1> y   = {{1.0}};
      const auto            rhs = [](double, const std::array<double, 1> &u,
                          std::array<double, 1> &d) { d[0] = -2 * u[0]; };
      for (int k = 0; k < n; ++k)
        runge_kutta4_step(rhs, k * 1.0 / n, 1.0 / n, y);
      errors.push_back(std::abs(y[0] - std::exp(-2.0)));
    }
  EXPECT_NEAR(std::log2(errors[0] / errors[1]), 4.0, 0.15);
  EXPECT_NEAR(std::log2(errors[1] / errors[2]), 4.0, 0.1);
}

TEST(ClosedLoopCirculation, RightHandSideConservesBloodVolume)
{
  for (const char *preset : {"regazzoni2022", "bucelli2023"})
    {
      const auto                  p = CirculationParameters::preset(preset);
      const ClosedLoopCirculation model(p, 0.8);
      std::mt19937                random(7);
      std::uniform_real_distribution<double> u(0.5, 1.5);
      for (int trial = 0; trial < 20; ++trial)
        {
          State c = p.initial;
          for (auto &x : c)
            x = (x == 0 ? 50.0 : x) * u(random);
          State d;
          model.rhs(0.8 * u(random), c, d);
          const double dV = d[V_LA] + d[V_LV] + d[V_RA] + d[V_RV] + p.AR_SYS.C * d[p_AR_SYS] +
                            p.VEN_SYS.C * d[p_VEN_SYS] + p.AR_PUL.C * d[p_AR_PUL] +
                            p.VEN_PUL.C * d[p_VEN_PUL];
          double scale = 0;
          for (unsigned int i = 0; i < 4; ++i)
            scale = std::max(scale, std::abs(d[i]));
          EXPECT_LE(std::abs(dV), 1e-12 * scale) << preset;
        }
    }
}

TEST(ClosedLoopCirculation, BloodVolumeDriftOverTenBeatsIsRoundOff)
{
  for (const char *preset : {"regazzoni2022", "bucelli2023"})
    {
      const ClosedLoopCirculation model(CirculationParameters::preset(preset), 0.8);
      double                      V_min, V_max;
      integrate(model, 1e-4, 0.0, 10 * 0.8, std::nullopt, &V_min, &V_max);
      EXPECT_LT((V_max - V_min) / V_max, 1e-10) << preset;
    }
}

TEST(ClosedLoopCirculation, FourthOrderInTimeWithSmoothValves)
{
  // Diastasis of the first beat, 450-620 ms: mitral and tricuspid valves open, aortic and
  // pulmonary closed, no valve switching and no activation breakpoint, so the solution is
  // smooth and RK4 must show its order. The start state comes from a fine run from t = 0.
  const ClosedLoopCirculation model(CirculationParameters::preset("regazzoni2022"), 0.8);
  const double                t0 = 0.45, t1 = 0.62;
  const State                 start     = integrate(model, 0.8 / 64000, 0.0, t0);
  const State                 reference = integrate(model, (t1 - t0) / 6400, t0, t1, start);
  std::vector<double>         errors;
  for (const int n : {50, 100, 200})
    errors.push_back(max_relative_difference(integrate(model, (t1 - t0) / n, t0, t1, start),
                                             reference));
  EXPECT_NEAR(std::log2(errors[0] / errors[1]), 4.0, 0.15) << errors[0] << " " << errors[1];
  EXPECT_NEAR(std::log2(errors[1] / errors[2]), 4.0, 0.15) << errors[1] << " " << errors[2];
}

TEST(ClosedLoopCirculation, WholeBeatConvergesThroughValveSwitches)
{
  // Across valve openings the smooth law's log-resistance moves through its whole range
  // within about 0.003 mmHg, i.e. within microseconds: at practical steps every switch is
  // a kink of the right-hand side and the observed order over a beat is erratic (between 2
  // and 4.8 from 0.8 ms down to 6 us). Check the accuracy at the default step and the mean
  // rate over the ladder.
  const ClosedLoopCirculation model(CirculationParameters::preset("regazzoni2022"), 0.8);
  const State                 reference = integrate(model, 0.8 / 256000, 0.0, 0.8);
  const double coarse = max_relative_difference(integrate(model, 0.8 / 1000, 0.0, 0.8), reference);
  const double fine = max_relative_difference(integrate(model, 0.8 / 32000, 0.0, 0.8), reference);
  const double at_default =
    max_relative_difference(integrate(model, 1e-4, 0.0, 0.8), reference);
  EXPECT_LT(at_default, 1e-8);
  EXPECT_GT(std::log2(coarse / fine) / 5.0, 2.5) << coarse << " " << fine;
}

TEST(ClosedLoopCirculation, RightHandSideAtAHandComputedState)
{
  // Sharp valves, t = 0.1 s: LV contracting, RA passive. Values typed from the equations
  // of Regazzoni et al. 2022 / the reference paper's appendix B (with R_VEN^SYS).
  auto p        = CirculationParameters::preset("regazzoni2022");
  p.valve_law   = ValveLaw::sharp;
  const ClosedLoopCirculation model(p, 0.8);
  State c = {{70, 110, 60, 140, 95, 28, 30, 22, 60, 70, 80, 90}};
  State d;
  model.rhs(0.1, c, d);
  const double phi_LV = 0.5 * (1 - std::cos(M_PI * 0.1 / (0.34 * 0.8)));
  const double p_LV = (0.08 + 2.75 * phi_LV) * (110 - 5);
  // The atria are still relaxing at t = 0.1 s (until 0.64 + 0.272 - 0.8 = 0.112 s).
  const ElastanceChamber la(p.LA, 0.8), ra(p.RA, 0.8);
  const double p_LA_exact = la.pressure(0.1, 70), p_RA = ra.pressure(0.1, 60);
  const double Q_MV = p_LA_exact >= p_LV ? (p_LA_exact - p_LV) / p.R_min : (p_LA_exact - p_LV) / p.R_max;
  const double Q_AV = p_LV >= 95 ? (p_LV - 95) / p.R_min : (p_LV - 95) / p.R_max;
  EXPECT_NEAR(d[V_LV], Q_MV - Q_AV, 1e-9 * std::abs(Q_AV));
  EXPECT_NEAR(d[p_AR_SYS], (Q_AV - 60) / 1.2, 1e-9 * std::abs(Q_AV));
  EXPECT_NEAR(d[Q_VEN_SYS], (28 - p_RA - 0.26 * 70) / 5e-4, 1e-9);
  EXPECT_NEAR(d[Q_AR_SYS], (95 - 28 - 0.8 * 60) / 5e-3, 1e-9);
  EXPECT_NEAR(d[p_VEN_PUL], (80 - 90) / 16.0, 1e-12);
}

TEST(ClosedLoopCirculation, ExternalLeftHeartTakesTheGivenFlows)
{
  auto                  p = CirculationParameters::preset("bucelli2023");
  ClosedLoopCirculation model(p, 0.8, ClosedLoopCirculation::LeftHeart::external);
  State                 c = p.initial;
  model.set_left_heart_flows(c, 90.0, 300.0);
  State d;
  model.rhs(0.2, c, d);
  EXPECT_EQ(d[V_LA], 0.0);
  EXPECT_EQ(d[V_LV], 0.0);
  EXPECT_EQ(d[Q_VEN_PUL], 0.0);
  // The 0D part gains what the 3D left heart ejects and loses what it draws in.
  const double dV = d[V_RA] + d[V_RV] + p.AR_SYS.C * d[p_AR_SYS] + p.VEN_SYS.C * d[p_VEN_SYS] +
                    p.AR_PUL.C * d[p_AR_PUL] + p.VEN_PUL.C * d[p_VEN_PUL];
  EXPECT_NEAR(dV, 300.0 - 90.0, 1e-9);
  EXPECT_NEAR(model.evaluate(0.2, c).p_AO, c[p_AR_SYS] + 0.07 * 300.0, 1e-12);
  EXPECT_NEAR(model.pulmonary_outlet_pressure(c), c[p_VEN_PUL] - 0.025 * 90.0, 1e-12);
  // A 3D step that ends at Q' = 95 mL/s: p - Z (Q' - Q) is appendix B's p_LA^in with
  // dQ/dt = (Q' - Q)/Δt at Q'.
  const double dt = 2e-4, Q_end = 95.0;
  EXPECT_NEAR(model.pulmonary_outlet_pressure(c) - model.pulmonary_vein_impedance(dt) * (Q_end - 90.0),
              c[p_VEN_PUL] - 0.025 * Q_end - 2.083e-4 * (Q_end - 90.0) / dt, 1e-12);
}
