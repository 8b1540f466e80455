#include "cavity_coupling.h"

#include "cavity.h"
#include "fluid_coupling.h"

#include "errors.h"

#include <cmath>

namespace heart::circulation
{
  namespace
  {
    /// The pressure step [mmHg] of dV_0D/dp's difference quotient: far above the round-off of
    /// V_0D (mL), far below the pressure changes that switch a valve.
    constexpr double difference_pressure = 1e-4;
  } // namespace

  CavityCoupling::CavityCoupling(const RunContext &context)
    : coupling(std::make_unique<coupling::Coupling>(context.coupling_settings()))
  {
    for (const auto &c : coupling::cavity_channels())
      coupling->add_channel(c);
    coupling->initialize();
    implicit = std::make_unique<coupling::ImplicitCoupling>(*coupling, "cavity_control",
                                                            context.implicit_settings());
  }

  double CavityCoupling::initial_volume()
  {
    std::vector<double> V;
    coupling->receive("V_LV", 0, 0, V);
    return V[0] / m3_per_mL;
  }

  unsigned int CavityCoupling::iterate(long step, double &p,
                                       const std::function<double(double)> &advance)
  {
    std::vector<double> x = {std::isnan(previous_pressure) ? p : 2 * p - previous_pressure};
    const auto          G = [&](const std::vector<double> &pk, int k) {
      coupling->send("p_LV", step, k, {pk[0] * pascal_per_mmHg});
      // The 0D step at p last, so that the 0D state is the one computed with p.
      const double        V_shifted = advance(pk[0] + difference_pressure);
      const double        V_0D      = advance(pk[0]);
      std::vector<double> V_3D, C_3D;
      coupling->receive("V_LV", step, k, V_3D);
      coupling->receive("dVdp_LV", step, k, C_3D);
      const double dR = C_3D[0] / m3_per_mL * pascal_per_mmHg - (V_shifted - V_0D) / difference_pressure;
      if (!(dR > 0))
        throw RunError("circulation: the 3D-0D cavity iteration of step " + std::to_string(step) +
                       " has a non-positive dV_3D/dp - dV_0D/dp (" + std::to_string(dR) + " mL/mmHg at " +
                       std::to_string(pk[0]) + " mmHg): the cavity does not expand under pressure");
      return std::vector<double>{pk[0] + (V_0D - V_3D[0] / m3_per_mL) / dR};
    };
    // The last evaluation of G was at the returned iterate: the 0D state matches it.
    const unsigned int iterations = implicit->drive(step, x, G, {});
    previous_pressure             = p;
    p                             = x[0];
    return iterations;
  }

  std::vector<double> CavityCoupling::history() const
  {
    std::vector<double> flat = {previous_pressure};
    const auto          acceleration = implicit->history();
    flat.insert(flat.end(), acceleration.begin(), acceleration.end());
    return flat;
  }

  void CavityCoupling::restore_history(const std::vector<double> &flat)
  {
    if (flat.empty())
      throw RunError("CavityCoupling::restore_history: an empty history");
    previous_pressure = flat[0];
    implicit->restore_history(std::vector<double>(flat.begin() + 1, flat.end()));
  }
} // namespace heart::circulation
