#pragma once

#include "checkpoint.h"
#include "coupling.h"
#include "implicit_coupling.h"
#include "logger.h"
#include "progress.h"
#include "scene.h"
#include "timers.h"

#include <deal.II/base/parameter_handler.h>

#include <memory>
#include <optional>
#include <string>

namespace heart
{
  /// What a program gets to run with: its own communicator (never MPI_COMM_WORLD), the
  /// shared scene settings, its logger, its timers and its output folder.
  struct RunContext
  {
    MPI_Comm             comm;
    const SceneSettings &scene;
    Logger              &logger;
    Timers              &timers;
    std::string          output_dir;
    std::string          program;     ///< executable, e.g. "circulation_solver"
    std::string          participant; ///< scene name, e.g. "circulation"
    /// With --restart: the step of the checkpoints to continue from.
    std::optional<unsigned long> restart_step;

    /// The program's state at the end of its last two steps, which a failure writes.
    HeldCheckpoints held_checkpoints;

    /// Whether a checkpoint is due after `step` (Output/Checkpoint every, and the last step).
    bool checkpoint_due(unsigned long step, bool last) const
    {
      return last || (scene.checkpoint_every > 0 && step > 0 && step % scene.checkpoint_every == 0);
    }
    /// A writer for the state at the end of `step` (into <output>/checkpoint).
    std::unique_ptr<CheckpointWriter> checkpoint_writer(unsigned long step) const;
    /// The state at the end of `step`: written now if a checkpoint is due (returns true), and
    /// held in memory for a failure of the next steps either way.
    bool end_of_step(unsigned long step, std::unique_ptr<CheckpointWriter> state, bool last);

    /// Settings for this program's coupling::Coupling, from the scene.
    coupling::CouplingSettings coupling_settings() const;
    /// Acceleration and tolerances of the scene's implicit pairs.
    coupling::ImplicitSettings implicit_settings() const;
    /// Logs what a replay compared: per channel, the records and the largest difference.
    void report_replay(const std::vector<coupling::ReplayDifference> &differences) const;

    /// Progress of the time loop (file read by the launcher, ETA lines when alone).
    std::unique_ptr<ProgressReporter> make_progress(unsigned long n_steps, double end_time) const;
    /// Key figures go to <output>/summary.json (merged with other programs').
    std::string summary_file() const { return output_dir + "/summary.json"; }
  };

  /// One of the project's programs: it declares and validates its parameter subsection
  /// and runs. The shared command line, error handling, output folder, logs and timer
  /// table come from run_program().
  class Program
  {
  public:
    virtual ~Program() = default;

    /// Participant name in scenes (participants.def), e.g. "circulation".
    virtual std::string participant() const = 0;
    /// One line for --help.
    virtual std::string purpose() const = 0;

    /// Declares the program's own subsection.
    virtual void declare_parameters(dealii::ParameterHandler &prm) const = 0;
    /// Reads and validates it; throws InputError naming the key and value.
    virtual void parse_parameters(dealii::ParameterHandler &prm, const SceneSettings &scene) = 0;

    virtual void run(RunContext &context) = 0;

    /// Whether run() writes checkpoints and continues from RunContext::restart_step, for the
    /// parsed scene; --restart is refused otherwise.
    virtual bool supports_restart() const { return false; }
  };

  /// The main() of every program: --help, --print-defaults, --check FILE, or FILE to run.
  /// Returns the process exit code: 0 success, 2 bad input, 1 failure during the run.
  int run_program(int argc, char **argv, Program &program);
} // namespace heart
