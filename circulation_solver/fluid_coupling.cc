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

  void FluidCoupling::send_pressures(long step, double p_in, double p_out)
  {
    coupling->send("p_in", step, 0, {p_in * pascal_per_mmHg});
    coupling->send("p_out", step, 0, {p_out * pascal_per_mmHg});
  }
} // namespace heart::circulation
