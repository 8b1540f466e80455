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
