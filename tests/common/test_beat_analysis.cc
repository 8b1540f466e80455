#include "beat_analysis.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace heart;

TEST(BeatAnalysis, IndicatorsOfASyntheticBeat)
{
  // V_LV = 100 + 30 sin(2 pi t / T), p_LV = 60 + 60 sin, p_AO = 90 + 20 cos over two beats.
  const double T = 0.8, dt = 1e-4;
  BeatAnalysis analysis(T, dt);
  std::vector<BeatIndicators> beats;
  for (long n = 0; n <= long(std::lround(2 * T / dt)); ++n)
    {
      const double t = n * dt, s = std::sin(2 * M_PI * t / T);
      const BeatSample sample{t, 100 + 30 * s, 120 + 40 * s, 60 + 60 * s, 90 + 20 * std::cos(2 * M_PI * t / T),
                              0, false, false, 5000.0};
      if (auto b = analysis.add_sample(sample))
        beats.push_back(*b);
    }
  ASSERT_EQ(beats.size(), 2u);
  const BeatIndicators &b = beats[1];
  EXPECT_EQ(b.beat, 2u);
  EXPECT_NEAR(b.EDV, 130, 1e-6);
  EXPECT_NEAR(b.ESV, 70, 1e-6);
  EXPECT_NEAR(b.SV, 60, 1e-6);
  EXPECT_NEAR(b.EF, 100.0 * 60 / 130, 1e-6);
  EXPECT_NEAR(b.p_LV_max, 120, 1e-6);
  EXPECT_NEAR(b.p_AO_mean, 90, 1e-6);
  EXPECT_NEAR(b.p_AO_max, 110, 1e-9);
  EXPECT_NEAR(b.p_AO_min, 70, 1e-6);
  EXPECT_NEAR(b.RV_EDV, 160, 1e-6);
  EXPECT_EQ(b.blood_volume_drift, 0.0);
}

TEST(BeatAnalysis, PhasesFromTheValveStates)
{
  // Per beat of 0.8 s: filling (mitral valve open) 0-400 ms, both closed 400-450 ms, ejection
  // (aortic valve open) 450-750 ms, both closed 750-800 ms. V_LV rises from 50 to 120 mL in
  // filling, leaks 1.2 mL in the contraction, falls to 50.6 mL in ejection and leaks 0.6 mL
  // in the relaxation.
  const double T = 0.8, dt = 1e-4;
  BeatAnalysis analysis(T, dt);
  std::vector<BeatIndicators> beats;
  for (long n = 0; n <= long(std::lround(2 * T / dt)); ++n)
    {
      const double t = n * dt, s = 1e3 * std::fmod(t + 1e-9, T) - 1e-6; // ms into the beat
      const bool ejecting = s >= 450 && s < 750;
      double     V_LV;
      if (s < 400)
        V_LV = 50 + 70 * s / 400;
      else if (s < 450)
        V_LV = 120 - 1.2 * (s - 400) / 50;
      else if (ejecting)
        V_LV = 118.8 - 68.2 * (s - 450) / 300;
      else
        V_LV = 50.6 - 0.6 * (s - 750) / 50;
      const BeatSample sample{t, V_LV, 0, 0, 0, ejecting ? 300 : -1e-3, s < 400, ejecting, 5000.0};
      if (auto b = analysis.add_sample(sample))
        beats.push_back(*b);
    }
  ASSERT_EQ(beats.size(), 2u);
  const BeatIndicators &b = beats[1];
  EXPECT_NEAR(b.T_fil, 400, 0.11);
  EXPECT_NEAR(b.T_IVC, 50, 0.11);
  EXPECT_NEAR(b.T_ej, 300, 0.11);
  EXPECT_NEAR(b.T_IVR, 50, 0.11);
  EXPECT_NEAR(b.T_fil + b.T_IVC + b.T_ej + b.T_IVR, 800, 1e-9);
  EXPECT_NEAR(b.Q_AV_max, 300, 1e-12);
  EXPECT_NEAR(b.dV_IVC, 100 * 1.2 / b.EDV, 0.01);
  EXPECT_NEAR(b.dV_IVR, 100 * 0.6 / b.ESV, 0.02);
}
