#pragma once

#include "cavity.h"

#include "coupling.h"
#include "program.h"

#include <memory>
#include <utility>

namespace heart::circulation
{
  /// circulation_solver's end of the coupling with a 3D fluid model of the left heart
  /// (coupling_lib/left_heart_flow.h): SI on the channels, mmHg and mL inside the 0D model.
  class FluidCoupling
  {
  public:
    explicit FluidCoupling(const RunContext &context);

    /// Q_PV and Q_AV of step `step` [mL/s].
    std::pair<double, double> receive_flows(long step);
    /// A section pressure [mmHg] and its derivative by the section's outward flux [mmHg s/mL].
    struct SectionPressure
    {
      double p, dp_dF;
    };
    /// p_in and p_out after the step.
    void send_pressures(long step, SectionPressure p_in, SectionPressure p_out);
    std::vector<coupling::ReplayDifference> finish() { return coupling->finish(); }

    static std::vector<coupling::ChannelSpec> channels();

  private:
    std::unique_ptr<coupling::Coupling> coupling;
  };

  /// Unit conversions at the edge of the 0D model.
  using coupling::m3_per_mL;
  using coupling::pascal_per_mmHg;
} // namespace heart::circulation
