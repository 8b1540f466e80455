#pragma once

#include "fault_injection.h"
#include "logger.h"

#include <chrono>
#include <string>

namespace heart
{
  /// Progress of one program's time loop. Rank 0 keeps <output>/progress/<program>.json
  /// current (the launcher reads it for its single progress line). Run outside the launcher,
  /// the program itself logs a progress line with an ETA every few seconds.
  class ProgressReporter
  {
  public:
    /// `first_step` > 0 when a restart continues a run: the ETA counts from there.
    ProgressReporter(const std::string &program, const std::string &file, Logger &logger, MPI_Comm comm,
                     unsigned long n_steps, double end_time, unsigned long first_step = 0);

    /// Every time loop reports every step's end here, on every rank, so the reliability tests'
    /// injected faults (HEART_FAULT) strike at the same point of each program, and a stop asked
    /// by the user (coupling::stop_if_asked) happens at the same step on all its ranks.
    void update(unsigned long step, double time);
    /// Final state; `state` is "done" or "failed".
    void finish(const std::string &state);

    double elapsed_seconds() const;

  private:
    void write(const std::string &state) const;

    std::string                           file;
    Logger                               &logger;
    MPI_Comm                              comm;
    unsigned long                         n_steps, first_step, step = 0;
    double                                end_time, time = 0;
    bool                                  under_launcher;
    std::chrono::steady_clock::time_point start, last_write, last_log;
    FaultInjection                        fault;
  };

  /// "1 h 02 min", "3 min 05 s", "4.2 s".
  std::string format_duration(double seconds);
} // namespace heart
