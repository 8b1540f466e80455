#include "fluid_coupling.h"

#include "left_heart_flow.h"

namespace heart::circulation
{
  std::vector<coupling::ChannelSpec> FluidCoupling::channels() { return coupling::left_heart_flow_channels(); }

  FluidCoupling::FluidCoupling(const RunContext &context)
    : coupling(std::make_unique<coupling::Coupling>(context.coupling_settings()))
  {
    for (const auto &c : channels())
      coupling->add_channel(c);
    coupling->initialize();
  }

  std::pair<double, double> FluidCoupling::receive_flows(long step)
  {
    std::vector<double> Q_PV, Q_AV;
    coupling->receive("Q_PV", step, 0, Q_PV);
    coupling->receive("Q_AV", step, 0, Q_AV);
    return {Q_PV[0] / m3_per_mL, Q_AV[0] / m3_per_mL};
  }

  void FluidCoupling::send_pressures(long step, SectionPressure p_in, SectionPressure p_out)
  {
    const double impedance = pascal_per_mmHg / m3_per_mL; // mmHg s/mL -> Pa s/m^3
    coupling->send("p_in", step, 0, {p_in.p * pascal_per_mmHg, p_in.dp_dF * impedance});
    coupling->send("p_out", step, 0, {p_out.p * pascal_per_mmHg, p_out.dp_dF * impedance});
  }
} // namespace heart::circulation
