#include "beat_analysis.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

namespace heart
{
  std::vector<std::pair<std::string, std::string>> BeatIndicators::columns()
  {
    return {{"beat", ""},          {"EDV", "mL"},          {"ESV", "mL"},
            {"SV", "mL"},          {"EF", "%"},            {"p_LV_max", "mmHg"},
            {"p_AO_min", "mmHg"},  {"p_AO_mean", "mmHg"},  {"p_AO_max", "mmHg"},
            {"RV_EDV", "mL"},      {"RV_ESV", "mL"},       {"blood_volume", "mL"},
            {"blood_volume_drift", "relative"}, {"Q_AV_max", "mL/s"}, {"T_IVC", "ms"},
            {"T_ej", "ms"},        {"T_IVR", "ms"},        {"T_fil", "ms"},
            {"dV_IVC", "% of EDV"}, {"dV_IVR", "% of ESV"}};
  }

  std::vector<double> BeatIndicators::values() const
  {
    return {double(beat), EDV,      ESV,    SV,     EF,           p_LV_max,          p_AO_min,
            p_AO_mean,    p_AO_max, RV_EDV, RV_ESV, blood_volume, blood_volume_drift, Q_AV_max,
            T_IVC,        T_ej,     T_IVR,  T_fil,  dV_IVC,       dV_IVR};
  }

  double BeatIndicators::relative_change(const BeatIndicators &previous) const
  {
    const double now[]    = {EDV, ESV, p_LV_max, p_AO_mean, RV_EDV, RV_ESV};
    const double before[] = {previous.EDV,       previous.ESV,    previous.p_LV_max,
                             previous.p_AO_mean, previous.RV_EDV, previous.RV_ESV};
    double       change   = 0;
    for (unsigned int i = 0; i < 6; ++i)
      if (std::isfinite(now[i]) && std::isfinite(before[i])) // LV ones are 3D when coupled
        change = std::max(change, std::abs(now[i] - before[i]) / std::max(std::abs(before[i]), 1.0));
    return change;
  }

  void BeatIndicators::add_to(Summary &s) const
  {
    s.add("EDV_mL", EDV);
    s.add("ESV_mL", ESV);
    s.add("SV_mL", SV);
    s.add("EF_percent", EF);
    s.add("p_LV_max_mmHg", p_LV_max);
    s.add("p_AO_min_mmHg", p_AO_min);
    s.add("p_AO_mean_mmHg", p_AO_mean);
    s.add("p_AO_max_mmHg", p_AO_max);
    s.add("Q_AV_max_mL_per_s", Q_AV_max);
    s.add("T_IVC_ms", T_IVC);
    s.add("T_ej_ms", T_ej);
    s.add("T_IVR_ms", T_IVR);
    s.add("T_fil_ms", T_fil);
    s.add("dV_IVC_percent_of_EDV", dV_IVC);
    s.add("dV_IVR_percent_of_ESV", dV_IVR);
  }

  BeatAnalysis::BeatAnalysis(double period, double time_step, bool left_heart)
    : period(period)
    , half_step(0.5 * time_step)
    , left_heart(left_heart)
  {}

  void BeatAnalysis::start_beat(const BeatSample &s)
  {
    started       = true;
    t_start       = s.t;
    t_last        = s.t;
    p_AO_last     = s.p_AO;
    p_AO_integral = 0;
    V_LV_min = V_LV_max = s.V_LV;
    V_RV_min = V_RV_max = s.V_RV;
    p_LV_max            = s.p_LV;
    p_AO_min = p_AO_max = s.p_AO;
    blood_min = blood_max = blood_last = s.blood_volume;
    Q_AV_max                           = s.Q_AV;
    T_IVC = T_ej = T_IVR = T_fil = 0;
    IVC_min = IVR_min = std::numeric_limits<double>::infinity();
    IVC_max = IVR_max = -std::numeric_limits<double>::infinity();
  }

  void BeatAnalysis::accumulate(const BeatSample &s)
  {
    p_AO_integral += 0.5 * (s.t - t_last) * (s.p_AO + p_AO_last);
    const double dt_ms = 1e3 * (s.t - t_last);
    if (s.mitral_open)
      T_fil += dt_ms, last_open = Open::mitral;
    else if (s.aortic_open)
      T_ej += dt_ms, last_open = Open::aortic;
    else if (last_open == Open::mitral)
      {
        T_IVC += dt_ms;
        IVC_min = std::min(IVC_min, s.V_LV);
        IVC_max = std::max(IVC_max, s.V_LV);
      }
    else if (last_open == Open::aortic)
      {
        T_IVR += dt_ms;
        IVR_min = std::min(IVR_min, s.V_LV);
        IVR_max = std::max(IVR_max, s.V_LV);
      }
    Q_AV_max   = std::max(Q_AV_max, s.Q_AV);
    t_last     = s.t;
    p_AO_last  = s.p_AO;
    V_LV_min   = std::min(V_LV_min, s.V_LV);
    V_LV_max   = std::max(V_LV_max, s.V_LV);
    V_RV_min   = std::min(V_RV_min, s.V_RV);
    V_RV_max   = std::max(V_RV_max, s.V_RV);
    p_LV_max   = std::max(p_LV_max, s.p_LV);
    p_AO_min   = std::min(p_AO_min, s.p_AO);
    p_AO_max   = std::max(p_AO_max, s.p_AO);
    blood_min  = std::min(blood_min, s.blood_volume);
    blood_max  = std::max(blood_max, s.blood_volume);
    blood_last = s.blood_volume;
  }

  std::optional<BeatIndicators> BeatAnalysis::add_sample(const BeatSample &s)
  {
    if (!started)
      {
        start_beat(s);
        return std::nullopt;
      }
    accumulate(s);
    if (s.t < (beat + 1) * period - half_step)
      return std::nullopt;

    BeatIndicators b;
    b.beat               = beat + 1;
    b.EDV                = V_LV_max;
    b.ESV                = V_LV_min;
    b.SV                 = V_LV_max - V_LV_min;
    b.EF                 = 100.0 * b.SV / b.EDV;
    b.p_LV_max           = p_LV_max;
    b.p_AO_min           = p_AO_min;
    b.p_AO_max           = p_AO_max;
    b.p_AO_mean          = p_AO_integral / (t_last - t_start);
    b.RV_EDV             = V_RV_max;
    b.RV_ESV             = V_RV_min;
    b.blood_volume       = blood_last;
    b.blood_volume_drift = (blood_max - blood_min) / blood_max;
    b.Q_AV_max           = Q_AV_max;
    b.T_IVC              = T_IVC;
    b.T_ej               = T_ej;
    b.T_IVR              = T_IVR;
    b.T_fil              = T_fil;
    b.dV_IVC             = IVC_max >= IVC_min ? 100 * (IVC_max - IVC_min) / b.EDV : 0.0;
    b.dV_IVR             = IVR_max >= IVR_min ? 100 * (IVR_max - IVR_min) / b.ESV : 0.0;
    if (!left_heart)
      b.EDV = b.ESV = b.SV = b.EF = b.p_LV_max = b.T_IVC = b.T_ej = b.T_IVR = b.T_fil = b.dV_IVC = b.dV_IVR =
        std::numeric_limits<double>::quiet_NaN();
    ++beat;
    start_beat(s); // the boundary sample also opens the next beat
    return b;
  }

  void write_indicator_table(const std::string &file, const BeatIndicators &b, std::size_t beat)
  {
    // Normal ranges and the reference paper's values: its Table 2 (docs/benchmarks.md section 7).
    struct Row
    {
      const char *name, *unit;
      double      value, low, high, paper;
    };
    const Row rows[] = {{"EDV", "mL", b.EDV, 126, 208, 139.1},
                        {"ESV", "mL", b.ESV, 35, 80, 58.6},
                        {"SV", "mL", b.SV, 81, 137, 80.4},
                        {"EF", "%", b.EF, 49, 73, 57.8},
                        {"p_LV max", "mmHg", b.p_LV_max, 119 - 13, 119 + 13, 126.0},
                        {"Q_AV max", "mL/s", b.Q_AV_max, 427 - 129, 427 + 129, 510.0},
                        {"T_IVC", "ms", b.T_IVC, 51, 90, 64.2},
                        {"T_ej", "ms", b.T_ej, 230, 334, 261.0},
                        {"T_IVR", "ms", b.T_IVR, 50, 140, 94.2},
                        {"T_fil", "ms", b.T_fil, 280, 472, 379.0}};
    std::ofstream out(file);
    out << "Indicators of beat " << beat << " against the normal ranges and the reference paper (its Table 2)\n\n";
    out << std::left << std::setw(10) << "indicator" << std::setw(8) << "unit" << std::right << std::setw(10)
        << "this run" << std::setw(18) << "normal range" << std::setw(8) << "paper" << "\n";
    for (const Row &r : rows)
      {
        std::ostringstream range;
        range << r.low << "-" << r.high;
        const bool  inside = r.value >= r.low && r.value <= r.high;
        const char *note   = !std::isfinite(r.value) ? "   (3D: not here)" : (inside ? "" : "   outside");
        out << std::left << std::setw(10) << r.name << std::setw(8) << r.unit << std::right << std::fixed
            << std::setprecision(1) << std::setw(10) << r.value << std::setw(18) << range.str() << std::setw(8)
            << r.paper << note << "\n";
      }
    out << std::left << std::setw(10) << "LFS" << std::setw(8) << "%" << std::right << std::setw(10) << "-"
        << std::setw(18) << "13-21" << std::setw(8) << "17.8" << "   (needs the 3D wall)\n\n";
    // Scientific: a 3D cavity holds its volume to about 1e-5 %, which fixed notation shows as 0.
    out << std::scientific << std::setprecision(2) << "LV volume change with both valves closed: " << b.dV_IVC
        << " % of EDV (contraction), " << b.dV_IVR << " % of ESV (relaxation); paper 0.5 % and 0.6 %\n"
        << "blood volume drift over the beat: " << b.blood_volume_drift << " (relative)\n";
  }
} // namespace heart
