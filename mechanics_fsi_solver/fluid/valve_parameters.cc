#include "valve_parameters.h"

#include "errors.h"

#include <deal.II/base/utilities.h>

#include <cmath>

namespace heart::mechanics
{
  namespace
  {
    /// "name: value, name: value" -> map; a name may appear once.
    std::map<std::string, std::string> named_values(const std::string &text, const std::string &file, const std::string &key)
    {
      std::map<std::string, std::string> values;
      for (const std::string &item : dealii::Utilities::split_string_list(text, ','))
      {
        const auto colon = item.find(':');
        if (colon == std::string::npos)
          throw InputError(file, key, item, "each entry reads 'valve: value'");
        const std::string name = dealii::Utilities::trim(item.substr(0, colon));
        if (!values.emplace(name, dealii::Utilities::trim(item.substr(colon + 1))).second)
          throw InputError(file, key, text, "names the valve " + name + " twice");
      }
      return values;
    }

    double duration(const std::map<std::string, std::string> &values, const std::string &valve, const std::string &file,
                    const std::string &key)
    {
      const auto it = values.find(valve);
      if (it == values.end())
        throw InputError(file, key, "", "has no entry for the valve " + valve);
      double d = 0;
      try
      {
        d = std::stod(it->second);
      }
      catch (const std::exception &)
      {
        throw InputError(file, key, it->second, "is not a number");
      }
      if (!(d > 0 && d < 10))
        throw InputError(file, key, valve + ": " + it->second, "durations must be positive (seconds)");
      return d;
    }

    /// "opens to closes" of one valve, within the period when it is positive.
    ValveParameters::Timing parse_timing(const std::map<std::string, std::string> &values, const std::string &valve,
                                          double period, const std::string &file, const std::string &key)
    {
      const auto it = values.find(valve);
      if (it == values.end())
        throw InputError(file, key, "", "has no entry for the valve " + valve + " (State = timed)");
      const auto              to = it->second.find(" to ");
      ValveParameters::Timing t;
      try
      {
        if (to == std::string::npos)
          throw std::invalid_argument("no 'to'");
        t = {std::stod(it->second.substr(0, to)), std::stod(it->second.substr(to + 4))};
      }
      catch (const std::exception &)
      {
        throw InputError(file, key, valve + ": " + it->second, "each entry reads 'valve: opens to closes' in seconds");
      }
      if (!(t.opens >= 0 && t.opens < t.closes && (period == 0 || t.closes <= period)))
        throw InputError(file, key, valve + ": " + it->second,
                         "needs 0 <= opens < closes" + std::string(period > 0 ? " <= Timing period" : ""));
      return t;
    }
  } // namespace

  bool ValveParameters::Timing::open_at(double t, double period) const
  {
    const double tau = period > 0 ? t - period * std::floor(t / period) : t;
    return tau >= opens && tau < closes;
  }

  void ValveParameters::declare(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("Valves");
    prm.declare_entry("Valves", "", Anything(),
                      "The case folder's valves (valves.csv) that act on the flow, comma-separated (left heart: "
                      "MV, AV; the valve tube: valve); empty: none.");
    prm.declare_entry("Resistance", "1e5", Double(0), "R_k [kg/(m s)] of the resistive term (reference paper table).");
    prm.declare_entry("Half-thickness", "0.75e-3", Double(1e-6, 0.1), "epsilon_k [m] (reference paper table).");
    prm.declare_entry("Opening durations", "MV: 0.010, AV: 0.010, valve: 0.010", Anything(),
                      "Delta t^open per valve [s] (reference paper table).");
    prm.declare_entry("Closing durations", "MV: 0.030, AV: 0.080, valve: 0.030", Anything(),
                      "Delta t^close per valve [s] (reference paper table).");
    prm.declare_entry("Ramp shape", "-3", Double(-50, 50), "chi_k of the opening coefficient (reference paper table).");
    prm.declare_entry("Control volumes", "MV: LA > LV, AV: LV > AA, valve: upstream > downstream", Anything(),
                      "Per valve, the control volumes (control_volumes.csv) upstream > downstream: the valve "
                      "opens when the upstream mean pressure exceeds the downstream one and closes when it "
                      "falls below.");
    prm.declare_entry("State", "pressure", Selection("pressure|open|closed|timed"),
                      "pressure: opened and closed by the pressure jumps (the paper). open or closed: held so "
                      "(the leakage and pressure-drop measurements). timed: opened and closed at the Open "
                      "times, with the same ramps (a prescribed wall motion that must not meet closed "
                      "valves).");
    prm.declare_entry("Open times", "", Anything(),
                      "State = timed: per valve, when it starts to open and to close in each Timing period "
                      "[s], as 'MV: 0.41 to 0.72, AV: 0.04 to 0.35'.");
    prm.declare_entry("Timing period", "0", Double(0, 100),
                      "State = timed: the period of the Open times [s] (the heartbeat); 0: they are absolute.");
    prm.declare_entry("Band tolerance", "0.1", Double(0, 1),
                      "On a moving mesh a valve follows d_ALE; it keeps its band (and its signed distance) until "
                      "it has moved this fraction of its half-thickness. 0: rebuilt at every step.");
    prm.declare_entry("Valve velocity", "false", Bool(),
                      "Include the valve velocity u_Gamma = (dc/dt) d_k (relative to the moving domain) in the "
                      "resistive term; the reference paper neglects it (its appendix D).");
    prm.leave_subsection();
  }

  ValveParameters ValveParameters::parse(dealii::ParameterHandler &prm, const std::string &f)
  {
    ValveParameters p;
    prm.enter_subsection("Valves");
    const std::string key = "Mechanics/Fluid/Valves/";
    p.names                = dealii::Utilities::split_string_list(prm.get("Valves"), ',');
    p.riis.resistance      = prm.get_double("Resistance");
    p.riis.half_thickness  = prm.get_double("Half-thickness");
    const auto opening     = named_values(prm.get("Opening durations"), f, key + "Opening durations");
    const auto closing     = named_values(prm.get("Closing durations"), f, key + "Closing durations");
    const auto volumes     = named_values(prm.get("Control volumes"), f, key + "Control volumes");
    const double chi       = prm.get_double("Ramp shape");
    if (chi == 0)
      throw InputError(f, key + "Ramp shape", "0", "the ramp divides by 1 - exp(-chi); chi must not be 0");
    for (const std::string &name : p.names)
    {
      p.kinematics[name] = {duration(opening, name, f, key + "Opening durations"),
                            duration(closing, name, f, key + "Closing durations"), chi};
      const auto it = volumes.find(name);
      const auto gt = it == volumes.end() ? std::string::npos : it->second.find('>');
      if (gt == std::string::npos)
        throw InputError(f, key + "Control volumes", prm.get("Control volumes"),
                         "needs 'upstream > downstream' for the valve " + name);
      p.control_volumes[name] = {dealii::Utilities::trim(it->second.substr(0, gt)),
                                 dealii::Utilities::trim(it->second.substr(gt + 1))};
    }
    p.band_tolerance = prm.get_double("Band tolerance");
    p.valve_velocity = prm.get_bool("Valve velocity");
    const std::string state = prm.get("State");
    p.state = state == "open" ? State::open : state == "closed" ? State::closed : state == "timed" ? State::timed : State::pressure;
    p.timing_period = prm.get_double("Timing period");
    if (p.state != State::timed && !prm.get("Open times").empty())
      throw InputError(f, key + "Open times", prm.get("Open times"), "is used only with State = timed");
    if (p.state == State::timed)
    {
      const auto times = named_values(prm.get("Open times"), f, key + "Open times");
      for (const std::string &name : p.names)
        p.timing[name] = parse_timing(times, name, p.timing_period, f, key + "Open times");
    }
    prm.leave_subsection();
    return p;
  }
} // namespace heart::mechanics
