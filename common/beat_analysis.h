#pragma once

#include "summary.h"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace heart
{
  /// One sample of a heartbeat: the 0D model's state (circulation_solver) or the 3D left
  /// heart's chambers and valves (mechanics_fsi_solver), in mL, mmHg and mL/s. A value a model
  /// does not have is NaN.
  struct BeatSample
  {
    double t;
    double V_LV, V_RV;
    double p_LV, p_AO;
    double Q_AV;
    bool   mitral_open, aortic_open;
    double blood_volume;
  };

  /// Indicators of one heartbeat. EDV and ESV are the largest and smallest LV volume of
  /// the beat; the aortic pressure is the aortic root pressure p_AO.
  struct BeatIndicators
  {
    unsigned int beat = 0;         ///< 1 for the first heartbeat
    double       EDV, ESV, SV, EF; ///< mL, mL, mL, %
    double       p_LV_max;         ///< mmHg
    double       p_AO_min, p_AO_mean, p_AO_max;
    double       RV_EDV, RV_ESV;
    double       blood_volume;       ///< at the end of the beat [mL]
    double       blood_volume_drift; ///< (max - min) / max over the beat
    double       Q_AV_max;           ///< mL/s
    /// Phase durations [ms] from the valve states: filling while the mitral valve is open, ejection while the aortic valve is
    /// open, and the isovolumetric contraction (relaxation) while both are closed after the
    /// mitral (aortic) valve was last open. Each sample interval counts for the state at its
    /// end, so the durations are exact to a time step, and they add up to the period.
    double T_IVC, T_ej, T_IVR, T_fil;
    /// LV volume change (max - min) while both valves are closed, in % of EDV (contraction)
    /// and of ESV (relaxation): 0 in a 0D model with ideal valves, the check of a 3D cavity.
    double dV_IVC, dV_IVR;

    /// Column names with units, and the matching values, for the per-beat CSV.
    static std::vector<std::pair<std::string, std::string>> columns();
    std::vector<double> values() const;

    /// Largest relative change of the haemodynamic indicators against `previous`.
    double relative_change(const BeatIndicators &previous) const;
    /// The LV and aortic indicators with their units in the key (EDV_mL, ...).
    void add_to(Summary &summary) const;
  };

  /// indicators.txt: beat `number` against the normal ranges and the reference paper's values
  /// (its Table 2), with the isovolumetric volume changes and the blood volume drift.
  void write_indicator_table(const std::string &file, const BeatIndicators &beat, std::size_t number);

  /// Collects the samples of each heartbeat [k T, (k+1) T] and closes the beat when time
  /// reaches its end (within half a step).
  class BeatAnalysis
  {
  public:
    /// Without `left_heart` (it is 3D), the LV indicators are NaN.
    BeatAnalysis(double period, double time_step, bool left_heart = true);

    /// Returns the indicators of the beat this sample completes, if it completes one.
    std::optional<BeatIndicators> add_sample(const BeatSample &s);

  private:
    void start_beat(const BeatSample &s);
    void accumulate(const BeatSample &s);

    double       period, half_step;
    bool         left_heart;
    unsigned int beat = 0;
    bool         started = false;
    double       t_start, t_last, p_AO_last, p_AO_integral;
    double       V_LV_min, V_LV_max, V_RV_min, V_RV_max, p_LV_max, p_AO_min, p_AO_max;
    double       blood_min, blood_max, blood_last;
    double       Q_AV_max, T_IVC, T_ej, T_IVR, T_fil;
    double       IVC_min, IVC_max, IVR_min, IVR_max;
    /// Which valve was open last (kept across beats): it names an isovolumetric phase.
    enum class Open
    {
      unknown,
      mitral,
      aortic
    } last_open = Open::unknown;
  };
} // namespace heart
