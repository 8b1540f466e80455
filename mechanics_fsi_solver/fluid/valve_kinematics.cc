#include "valve_kinematics.h"

#include <cmath>

namespace heart::mechanics
{
  ValveKinematics::ValveKinematics(const Parameters &parameters, bool open)
    : p(parameters)
    , towards_open(open)
    , from(open ? 1.0 : 0.0)
  {}

  double ValveKinematics::ramp(double tau, double duration, double chi)
  {
    if (tau <= 0)
      return 0;
    if (tau >= duration)
      return 1;
    const double x = (1 - std::exp(-chi * tau / duration)) / (1 - std::exp(-chi));
    return 0.5 * (1 - std::cos(M_PI * x));
  }

  std::optional<ValveKinematics::Event> ValveKinematics::update(double t, double jump)
  {
    if (held || (towards_open ? !(jump < 0) : !(jump > 0)))
      return std::nullopt;
    from         = opening(t);
    start        = t;
    towards_open = !towards_open;
    return Event{t, towards_open, jump};
  }

  void ValveKinematics::hold(bool open)
  {
    held         = true;
    towards_open = open;
    from         = open ? 1.0 : 0.0;
    start        = -1e300;
  }

  double ValveKinematics::opening(double t) const
  {
    if (towards_open)
      return from + (1 - from) * ramp(t - start, p.opening_duration, p.chi);
    return from * (1 - ramp(t - start, p.closing_duration, p.chi));
  }
} // namespace heart::mechanics
