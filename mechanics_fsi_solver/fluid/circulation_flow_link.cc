#include "circulation_flow_link.h"

#include "left_heart_flow.h"

namespace heart::mechanics
{
  CirculationFlowLink::CirculationFlowLink(coupling::Coupling &link)
    : link(link)
  {
    for (const auto &c : coupling::left_heart_flow_channels())
      link.add_channel(c);
  }

  void CirculationFlowLink::exchange(long step, FluidDynamics &fluid, const std::map<unsigned int, bool> &sections)
  {
    // Q_PV flows in through the vein sections, Q_AV out through the aortic one.
    std::vector<unsigned int> veins, aorta;
    for (const auto &[id, inlet] : sections)
      (inlet ? veins : aorta).push_back(id);
    const double Q_PV = -fluid.flow_rate(veins), Q_AV = fluid.flow_rate(aorta);
    send_flows(step, Q_PV, Q_AV);
    const auto [p_in, p_out] = receive_pressures(step);
    // Each pressure with its derivative by the sections' outward flux, implicit in the step.
    fluid.set_section_pressure(veins, p_in[0], p_in[1], -Q_PV);
    fluid.set_section_pressure(aorta, p_out[0], p_out[1], Q_AV);
  }

  void CirculationFlowLink::send_flows(long step, double Q_PV, double Q_AV)
  {
    link.send("Q_PV", step, 0, {Q_PV});
    link.send("Q_AV", step, 0, {Q_AV});
  }

  std::pair<std::vector<double>, std::vector<double>> CirculationFlowLink::receive_pressures(long step)
  {
    std::vector<double> p_in, p_out;
    link.receive("p_in", step, 0, p_in);
    link.receive("p_out", step, 0, p_out);
    return {p_in, p_out};
  }
} // namespace heart::mechanics
