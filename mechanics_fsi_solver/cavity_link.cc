#include "cavity_link.h"

#include "cavity.h"

namespace heart::mechanics
{
  CavityLink::CavityLink(coupling::Coupling &coupling, const coupling::ImplicitSettings &implicit_settings)
    : link(coupling), settings(implicit_settings)
  {
    for (const auto &c : coupling::cavity_channels())
      link.add_channel(c);
  }

  void CavityLink::send_initial_volume(double volume)
  {
    link.send("V_LV", 0, 0, {volume});
  }

  unsigned int CavityLink::follow(long step, const std::function<std::array<double, 2>(double)> &volume_at)
  {
    if (!implicit)
      implicit = std::make_unique<coupling::ImplicitCoupling>(link, "cavity_control", settings);
    // No checkpoint: the solid's state within a step is its displacement, and Newton from the
    // last iterate (a nearby pressure) converges to the same d^{n+1}(p) as from d^n, faster.
    return implicit->follow(step,
                            [&](int k) {
                              std::vector<double> p;
                              link.receive("p_LV", step, k, p);
                              last_pressure        = p[0];
                              const auto [V, dVdp] = volume_at(p[0]);
                              link.send("V_LV", step, k, {V});
                              link.send("dVdp_LV", step, k, {dVdp});
                            },
                            {});
  }
} // namespace heart::mechanics
