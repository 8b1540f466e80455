#pragma once

#include "riis_valve.h"
#include "valve_kinematics.h"

#include <deal.II/base/parameter_handler.h>

#include <map>
#include <string>
#include <vector>

namespace heart::mechanics
{
  /// The RIIS valves of the fluid (subsection Mechanics/Fluid/Valves): which valves of the case
  /// folder are in, their resistance and thickness, their opening and closing durations, the
  /// control volumes whose pressure jump opens and closes each, or a state they are held in, or
  /// the times at which they open and close.
  /// It declares and parses itself; a bad value is an InputError naming the key.
  struct ValveParameters
  {
    std::vector<std::string> names; ///< of the case's valves (valves.csv); empty: none
    RiisValve::Parameters    riis;
    std::map<std::string, ValveKinematics::Parameters> kinematics;
    /// Per valve: the control volumes upstream and downstream (the jump is p_up - p_down).
    std::map<std::string, std::pair<std::string, std::string>> control_volumes;
    enum class State
    {
      pressure, ///< opened and closed by the pressure jump (the paper)
      open,     ///< held open
      closed,   ///< held closed
      timed     ///< opened and closed at prescribed times (kinematic scenes)
    };
    State state = State::pressure;
    /// State = timed: when in each period a valve starts to open and to close [s]; its
    /// transitions then follow the paper's ramps as with the pressure jump.
    struct Timing
    {
      double opens  = 0;
      double closes = 0;
      /// Asked to be open at t: within [opens, closes) of t's period (of the whole time line
      /// if period is 0).
      bool open_at(double t, double period) const;
    };
    std::map<std::string, Timing> timing;
    double                        timing_period = 0; ///< [s]
    /// A valve that only follows the mesh keeps its band until it has moved this fraction of ε.
    double band_tolerance = 0.1;
    /// The valve velocity u_Γ = ċ d_k in the resistive term (the paper neglects it).
    bool valve_velocity = false;

    static void            declare(dealii::ParameterHandler &prm);
    static ValveParameters parse(dealii::ParameterHandler &prm, const std::string &file);
  };
} // namespace heart::mechanics
