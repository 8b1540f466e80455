#pragma once

#include <optional>

namespace heart::mechanics
{
  /// The opening coefficient c_k(t) of a RIIS valve (reference paper appendix D): 0 closed, 1
  /// open. The valve starts to open at the first instant the pressure jump across it (upstream
  /// minus downstream) is positive, and to close at the first instant it is negative; each
  /// transition follows the paper's ramp over its prescribed duration. A reversal during a
  /// transition starts the other one from the current c (the paper's formula assumes each
  /// transition completes; ours reduces to it when it does).
  class ValveKinematics
  {
  public:
    struct Parameters
    {
      double opening_duration = 0.01; ///< Δt^open [s] (paper table: 10 ms for MV and AV)
      double closing_duration = 0.03; ///< Δt^close [s] (paper table: MV 30 ms, AV 80 ms)
      double chi              = -3;   ///< χ, the ramp's shape (paper table: -3)
    };
    struct Event
    {
      double t;      ///< [s]
      bool   opens;  ///< or closes
      double jump;   ///< the pressure jump that triggered it [Pa]
    };

    ValveKinematics(const Parameters &p, bool open);

    /// The paper's ramp from 0 to 1 over `duration`: ½(1 - cos(π (1 - e^(-χ τ/Δt)) / (1 - e^(-χ)))),
    /// 0 before τ = 0 and 1 after τ = Δt.
    static double ramp(double tau, double duration, double chi);

    /// The pressure jump at time t; returns the event if it starts a transition.
    std::optional<Event> update(double t, double jump);
    /// Fixes the valve open or closed (the measurements with a valve held in one state).
    void hold(bool open);
    /// c_k(t), for t at or after the last update.
    double opening(double t) const;
    /// Opening or open (the state the last pressure jump asked for).
    bool opening_or_open() const { return towards_open; }

  private:
    Parameters p;
    bool       towards_open;
    double     start = -1e300; ///< the current transition's start time
    double     from  = 0;      ///< c at that time
    bool       held  = false;
  };
} // namespace heart::mechanics
