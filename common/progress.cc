#include "progress.h"

#include "job.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace heart
{
  std::string format_duration(double seconds)
  {
    char text[48];
    if (seconds < 60)
      std::snprintf(text, sizeof text, "%.1f s", seconds);
    else if (seconds < 3600)
      std::snprintf(text, sizeof text, "%d min %02d s", int(seconds) / 60, int(seconds) % 60);
    else
      std::snprintf(text, sizeof text, "%d h %02d min", int(seconds) / 3600,
                    (int(seconds) % 3600) / 60);
    return text;
  }

  ProgressReporter::ProgressReporter(const std::string &program, const std::string &file, Logger &logger,
                                     MPI_Comm comm, unsigned long n_steps, double end_time, unsigned long first_step)
    : file(file)
    , logger(logger)
    , comm(comm)
    , n_steps(n_steps)
    , first_step(first_step)
    , step(first_step)
    , end_time(end_time)
    , under_launcher(std::getenv("HEART_LAUNCHER") != nullptr)
    , start(std::chrono::steady_clock::now())
    , last_write(start)
    , last_log(start)
    , fault(program)
  {
    write("running");
  }

  double ProgressReporter::elapsed_seconds() const
  {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  void ProgressReporter::update(unsigned long new_step, double new_time)
  {
    fault.at_step(new_step);
    if (new_step < n_steps) // after the last step there is nothing left to stop
      coupling::stop_if_asked(comm);
    step          = new_step;
    time          = new_time;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_write > std::chrono::milliseconds(250))
      {
        write("running");
        last_write = now;
      }
    if (!under_launcher && now - last_log > std::chrono::seconds(5))
      {
        const double wall = elapsed_seconds();
        const double done = double(step - std::min(step, first_step));
        const double eta  = done > 0 ? wall * double(n_steps - step) / done : 0.0;
        char         line[160];
        std::snprintf(line, sizeof line, "step %lu/%lu  t = %.4f s  wall %s  ETA %s", step,
                      n_steps, time, format_duration(wall).c_str(), format_duration(eta).c_str());
        logger.info(line);
        last_log = now;
      }
  }

  void ProgressReporter::finish(const std::string &state)
  {
    write(state);
  }

  void ProgressReporter::write(const std::string &state) const
  {
    if (!logger.is_root())
      return;
    const std::string aside = file + ".tmp";
    {
      std::ofstream out(aside, std::ios::trunc);
      out << "{\"state\": \"" << state << "\", \"step\": " << step << ", \"first_step\": " << first_step
          << ", \"steps\": " << n_steps
          << ", \"time\": " << time << ", \"end_time\": " << end_time
          << ", \"wall\": " << elapsed_seconds() << "}\n";
    }
    std::rename(aside.c_str(), file.c_str());
  }
} // namespace heart
