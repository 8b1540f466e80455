#pragma once

#include "coupling.h"
#include "fluid_dynamics.h"

#include <map>
#include <vector>

#include <utility>

namespace heart::mechanics
{
  /// The fluid's end of the coupling with circulation_solver (coupling_lib/left_heart_flow.h;
  /// reference paper sec. 2.8 and steps 2-4 of its sec. 3.1): in step n+1 it sends the section
  /// flows Q_PV^{n+1} and Q_AV^{n+1} of u^n - u_ALE^{n+1}, and receives the section pressures
  /// p_in^{n+1} and p_out^{n+1} of the circulation's step, which the sections take with the 0D
  /// model's impedance implicitly (FluidDynamics::set_section_pressure). It declares its channels on the
  /// program's coupling, which the caller initializes and finishes.
  class CirculationFlowLink
  {
  public:
    explicit CirculationFlowLink(coupling::Coupling &link);
    /// The exchange of step n+1 for `fluid`, whose sections (id: is a vein inlet) take the
    /// pressures: Q^{n+1} of its u^n - u_ALE^{n+1} out, p^{n+1} in as their Neumann data.
    void exchange(long step, FluidDynamics &fluid, const std::map<unsigned int, bool> &sections);
  private:
    /// [m^3/s]: into the atrium through the vein sections, out through the aortic section.
    void send_flows(long step, double Q_PV, double Q_AV);
    /// p_in and p_out [Pa], each with its derivative by the outward flux [Pa s/m^3].
    std::pair<std::vector<double>, std::vector<double>> receive_pressures(long step);

    coupling::Coupling &link;
  };
} // namespace heart::mechanics
