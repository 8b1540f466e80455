#pragma once

#include "schema.h"

#include <vector>

namespace heart::coupling
{
  /// The mechanics_fsi_solver - ale_solver channels of docs/architecture.md, the staggered
  /// step: the wall displacement d^n at the fluid mesh's vertices on Σ (mesh "sigma") goes to
  /// ale_solver, which lifts it and sends d_ALE^{n+1} at every fluid vertex (mesh "fluid").
  /// SI units.
  inline std::vector<ChannelSpec> fluid_domain_channels()
  {
    return {{"d_Sigma", "sigma", 3, "mechanics", "ale", "d^n on Σ, before the lifting"},
            {"d_ALE", "fluid", 3, "ale", "mechanics", "d_ALE^{n+1} at the fluid vertices, after the lifting"}};
  }
} // namespace heart::coupling
