#pragma once

#include "circulation_parameters.h"
#include "elastance_chamber.h"
#include "valve.h"

#include <string>
#include <vector>

namespace heart::circulation
{
  /// Pressures and valve flows that follow algebraically from the state at time t.
  struct Algebraic
  {
    double p_LA, p_LV, p_RA, p_RV;
    double Q_MV, Q_AV, Q_TV, Q_PV;
    double p_AO; ///< aortic root (the 3D outlet's p_out): p_AR^SYS + R_upstream Q_AV
  };

  /// The closed-loop lumped-parameter circulation: four elastance chambers, four
  /// non-ideal diode valves, systemic and pulmonary arteries and veins as RLC compartments.
  /// Regazzoni et al. 2022, J Comput Phys 457:111083, eqs. (A.1)-(A.4); the right heart
  /// and the RLC compartments as in the reference paper's appendix B (there with the
  /// systemic venous resistance R_VEN^SYS in the Q_VEN^SYS equation, where the paper
  /// prints R_AR^SYS). Units mmHg, mL, s.
  class ClosedLoopCirculation
  {
  public:
    /// Where the left atrium, left ventricle, mitral and aortic valves live.
    enum class LeftHeart
    {
      elastance, ///< in this model, as elastance chambers and diode valves
      /// in a 3D fluid model (reference paper sec. 2.8): LA, LV, MV and AV are dropped,
      /// Q_VEN^PUL and Q_AV are inputs, and V_LA, V_LV stay frozen
      external,
      /// the LV cavity is 3D (electromechanics): its pressure is an input, and V_LV is the
      /// 0D volume balance that the 3D cavity volume must match
      cavity
    };

    ClosedLoopCirculation(const CirculationParameters &parameters, double period,
                          LeftHeart left_heart = LeftHeart::elastance);

    /// With an external left heart: the flows the 3D model computed for this step [mL/s].
    /// Q_VEN^PUL replaces the pulmonary venous state; Q_AV enters the systemic arteries.
    void set_left_heart_flows(State &c, double pulmonary_venous, double aortic);

    /// With a 3D LV cavity: the cavity pressure of this iteration [mmHg].
    void set_cavity_pressure(double p) { cavity_pressure = p; }

    /// Pressure at the pulmonary-vein outlet, p_LA^in = p_VEN^PUL - R Q - L dQ/dt (reference
    /// paper, appendix B, last equation), without its inertia: p_VEN^PUL - R Q at the flow of
    /// c. A 3D step that ends at the flow Q' takes p - Z (Q' - Q), Z = R + L/Δt
    /// (pulmonary_vein_impedance), which is the equation with dQ/dt = (Q' - Q)/Δt, implicit.
    double pulmonary_outlet_pressure(const State &c) const;
    /// Z = -dp_LA^in/dQ over a step Δt [mmHg s/mL]. The change of p_VEN^PUL itself with Q
    /// within the step (Δt/C, 5e-6 of Z for the reference paper's veins) is left out, as is
    /// that of p_AR^SYS in the aorta's R_upstream (1.3e-3 of it).
    double pulmonary_vein_impedance(double dt) const;

    Algebraic evaluate(double t, const State &c) const;
    /// dc/dt at (t, c).
    void rhs(double t, const State &c, State &dcdt) const;
    /// Blood in the chambers plus C p in each compartment (unstressed volumes zero, as in
    /// the reference paper sec. 4.5). The equations conserve it exactly; with an external
    /// left heart it counts the 0D part only (the 3D model holds the rest).
    double total_blood_volume(const State &c) const;

    const State &initial_state() const { return parameters.initial; }
    const CirculationParameters &parameter_set() const { return parameters; }

    static const std::vector<std::string> &state_names();
    static const std::vector<std::string> &state_units();

  private:
    CirculationParameters parameters;
    ElastanceChamber      LA, LV, RA, RV;
    Valve                 valve;
    LeftHeart             left_heart;
    double                external_Q_AV = 0, cavity_pressure = 0;
  };
} // namespace heart::circulation
