#include "closed_loop_circulation.h"

#include <limits>

namespace heart::circulation
{
  ClosedLoopCirculation::ClosedLoopCirculation(const CirculationParameters &parameters,
                                               double                       period,
                                               LeftHeart                    left_heart)
    : parameters(parameters)
    , LA(parameters.LA, period)
    , LV(parameters.LV, period)
    , RA(parameters.RA, period)
    , RV(parameters.RV, period)
    , valve(parameters.R_min, parameters.R_max, parameters.valve_law)
    , left_heart(left_heart)
  {}

  void ClosedLoopCirculation::set_left_heart_flows(State &c, double pulmonary_venous, double aortic)
  {
    c[Q_VEN_PUL]  = pulmonary_venous;
    external_Q_AV = aortic;
  }

  double ClosedLoopCirculation::pulmonary_outlet_pressure(const State &c) const
  {
    return c[p_VEN_PUL] - parameters.VEN_PUL.R * c[Q_VEN_PUL];
  }

  double ClosedLoopCirculation::pulmonary_vein_impedance(double dt) const
  {
    return parameters.VEN_PUL.R + parameters.VEN_PUL.L / dt;
  }


  Algebraic ClosedLoopCirculation::evaluate(double t, const State &c) const
  {
    Algebraic a;
    a.p_LA = LA.pressure(t, c[V_LA]);
    a.p_LV = left_heart == LeftHeart::cavity ? cavity_pressure : LV.pressure(t, c[V_LV]);
    a.p_RA = RA.pressure(t, c[V_RA]);
    a.p_RV = RV.pressure(t, c[V_RV]);
    if (left_heart == LeftHeart::external)
      {
        a.p_LA = a.p_LV = std::numeric_limits<double>::quiet_NaN(); // known to the 3D model
        a.Q_MV          = std::numeric_limits<double>::quiet_NaN();
        a.Q_AV          = external_Q_AV;
      }
    else
      {
        a.Q_MV = valve.flow(a.p_LA, a.p_LV);
        // The aortic valve and R_upstream act in series between p_LV and p_AR^SYS; the
        // switch is driven by p_LV - p_AR^SYS, which has the sign of the jump across the
        // valve itself.
        a.Q_AV = valve.flow(a.p_LV, c[p_AR_SYS], parameters.R_upstream_SYS);
      }
    a.Q_TV = valve.flow(a.p_RA, a.p_RV);
    a.Q_PV = valve.flow(a.p_RV, c[p_AR_PUL]);
    a.p_AO = c[p_AR_SYS] + parameters.R_upstream_SYS * a.Q_AV;
    return a;
  }

  void ClosedLoopCirculation::rhs(double t, const State &c, State &dcdt) const
  {
    const Algebraic              a = evaluate(t, c);
    const CirculationParameters &p = parameters;

    dcdt[V_LA] = c[Q_VEN_PUL] - a.Q_MV;
    dcdt[V_LV] = a.Q_MV - a.Q_AV;
    dcdt[V_RA] = c[Q_VEN_SYS] - a.Q_TV;
    dcdt[V_RV] = a.Q_TV - a.Q_PV;

    dcdt[p_AR_SYS]  = (a.Q_AV - c[Q_AR_SYS]) / p.AR_SYS.C;
    dcdt[p_VEN_SYS] = (c[Q_AR_SYS] - c[Q_VEN_SYS]) / p.VEN_SYS.C;
    dcdt[p_AR_PUL]  = (a.Q_PV - c[Q_AR_PUL]) / p.AR_PUL.C;
    dcdt[p_VEN_PUL] = (c[Q_AR_PUL] - c[Q_VEN_PUL]) / p.VEN_PUL.C;

    // (L/R) dQ/dt = -Q - (p_down - p_up)/R, i.e. L dQ/dt = p_up - p_down - R Q.
    dcdt[Q_AR_SYS]  = (c[p_AR_SYS] - c[p_VEN_SYS] - p.AR_SYS.R * c[Q_AR_SYS]) / p.AR_SYS.L;
    dcdt[Q_VEN_SYS] = (c[p_VEN_SYS] - a.p_RA - p.VEN_SYS.R * c[Q_VEN_SYS]) / p.VEN_SYS.L;
    dcdt[Q_AR_PUL]  = (c[p_AR_PUL] - c[p_VEN_PUL] - p.AR_PUL.R * c[Q_AR_PUL]) / p.AR_PUL.L;
    dcdt[Q_VEN_PUL] = (c[p_VEN_PUL] - a.p_LA - p.VEN_PUL.R * c[Q_VEN_PUL]) / p.VEN_PUL.L;

    if (left_heart == LeftHeart::external)
      {
        // LA and LV are 3D; the pulmonary venous flow is the 3D inflow, held over the step.
        dcdt[V_LA] = dcdt[V_LV] = 0;
        dcdt[Q_VEN_PUL]         = 0;
      }
  }

  double ClosedLoopCirculation::total_blood_volume(const State &c) const
  {
    const CirculationParameters &p = parameters;
    const double left = left_heart == LeftHeart::external ? 0.0 : c[V_LA] + c[V_LV];
    return left + c[V_RA] + c[V_RV] + p.AR_SYS.C * c[p_AR_SYS] +
           p.VEN_SYS.C * c[p_VEN_SYS] + p.AR_PUL.C * c[p_AR_PUL] + p.VEN_PUL.C * c[p_VEN_PUL];
  }

  const std::vector<std::string> &ClosedLoopCirculation::state_names()
  {
    static const std::vector<std::string> names = {
      "V_LA",      "V_LV",     "V_RA",      "V_RV",     "p_AR_SYS", "p_VEN_SYS",
      "p_AR_PUL",  "p_VEN_PUL", "Q_AR_SYS", "Q_VEN_SYS", "Q_AR_PUL", "Q_VEN_PUL"};
    return names;
  }

  const std::vector<std::string> &ClosedLoopCirculation::state_units()
  {
    static const std::vector<std::string> units = {"mL",   "mL",   "mL",   "mL",
                                                   "mmHg", "mmHg", "mmHg", "mmHg",
                                                   "mL/s", "mL/s", "mL/s", "mL/s"};
    return units;
  }
} // namespace heart::circulation
