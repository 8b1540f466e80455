#pragma once

#include "schema.h"

#include <vector>

namespace heart::coupling
{
  /// The channels between circulation_solver and a 3D fluid model of the left heart in
  /// mechanics_fsi_solver (reference paper sec. 2.8 and steps 2-3 of its sec. 3.1), SI:
  ///   Q_PV  (mechanics -> circulation): pulmonary venous flow into the left atrium [m^3/s],
  ///         -∫ (u^n - u_ALE^{n+1})·n over the pulmonary-vein sections (n outward);
  ///   Q_AV  (mechanics -> circulation): ∫ (u^n - u_ALE^{n+1})·n over the aortic section [m^3/s];
  ///   p_in  (circulation -> mechanics): the Neumann pressure of the vein sections [Pa] at the
  ///         sent Q_PV, p_VEN^PUL - R Q_PV, and its derivative with respect to their outward
  ///         flux F = -Q_PV, R + L/Δt [Pa s/m^3]. The sections take p_in + (dp/dF) (F - F_sent)
  ///         with F of the step's solution: the veins' inertia implicit in the 3D step;
  ///   p_out (circulation -> mechanics): p_AR^SYS + R_upstream Q_AV at the aortic section [Pa],
  ///         and its derivative with respect to the outward flux Q_AV, R_upstream [Pa s/m^3].
  /// The flows leave mechanics after its ALE update, the pressures the circulation after its
  /// Runge-Kutta step: both with the step's number.
  inline std::vector<ChannelSpec> left_heart_flow_channels()
  {
    return {{"Q_PV", "", 1, "mechanics", "circulation", "after ALE update"},
            {"Q_AV", "", 1, "mechanics", "circulation", "after ALE update"},
            {"p_in", "", 2, "circulation", "mechanics", "after circulation step"},
            {"p_out", "", 2, "circulation", "mechanics", "after circulation step"}};
  }
} // namespace heart::coupling
