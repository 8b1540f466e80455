#pragma once

#include "schema.h"

#include <vector>

namespace heart::coupling
{
  /// The channels carry SI; the circulation works in mmHg and mL.
  constexpr double pascal_per_mmHg = 133.322387415;
  constexpr double m3_per_mL       = 1e-6;

  /// The circulation_solver - mechanics_fsi_solver channels of the 3D-0D cavity coupling
  /// (docs/coupling.md, "The 3D-0D cavity coupling"). SI units. V_LV at step 0 is the cavity
  /// volume after the mechanics ramp: the 0D model starts from it. dVdp_LV [m^3/Pa] comes with
  /// every V_LV of the iterations.
  inline std::vector<ChannelSpec> cavity_channels()
  {
    return {{"p_LV", "", 1, "circulation", "mechanics", "implicit 3D-0D iteration"},
            {"V_LV", "", 1, "mechanics", "circulation", "implicit 3D-0D iteration; step 0: the initial volume"},
            {"dVdp_LV", "", 1, "mechanics", "circulation", "implicit 3D-0D iteration: the 3D compliance dV/dp"},
            {"cavity_control", "", 1, "circulation", "mechanics", "implicit 3D-0D iteration"}};
  }
} // namespace heart::coupling
