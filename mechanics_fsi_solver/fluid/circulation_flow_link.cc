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
    double Q_PV = 0, Q_AV = 0;
    for (const auto &[id, inlet] : sections)
      if (inlet)
        Q_PV -= fluid.flow_rate(id);
      else
        Q_AV += fluid.flow_rate(id);
    send_flows(step, Q_PV, Q_AV);
    const auto [p_in, p_out] = receive_pressures(step);
    for (const auto &[id, inlet] : sections)
      fluid.set_section_pressure(id, inlet ? p_in : p_out);
  }

  void CirculationFlowLink::send_flows(long step, double Q_PV, double Q_AV)
  {
    link.send("Q_PV", step, 0, {Q_PV});
    link.send("Q_AV", step, 0, {Q_AV});
  }

  std::pair<double, double> CirculationFlowLink::receive_pressures(long step)
  {
    std::vector<double> p_in, p_out;
    link.receive("p_in", step, 0, p_in);
    link.receive("p_out", step, 0, p_out);
    return {p_in.at(0), p_out.at(0)};
  }
} // namespace heart::mechanics
