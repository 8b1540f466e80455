#pragma once

#include "checkpoint.h"
#include "ale_parameters.h"
#include "block_linear_solver.h"
#include "cell_matrix.h"
#include "csv_writer.h"
#include "field_series.h"
#include "mechanics_link.h"
#include "mesh_lifting.h"
#include "newton_solver.h"
#include "program.h"
#include "simplex_space.h"
#include "summary.h"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace heart::ale
{
  /// ale_solver's driver: the lifting block's system (its matrix, GMRES or CG with GAMG and
  /// the rigid-body modes), Newton and the time loop. Each step is the reference paper's
  /// step 1 for the fluid domain: the wall displacement of the step gives d_ALE^{n+1}; the
  /// mesh quality goes to ale.csv and the log.
  class LiftingDriver
  {
  public:
    /// Outputs go to `output_dir` (the program's output folder, or one lifting's folder of the
    /// stress test).
    LiftingDriver(RunContext &context, const AleParameters &parameters, const TetMesh &mesh, const std::string &output_dir);
    /// The time loop; with a link, each step's wall displacement is received (d^n) and its
    /// d_ALE^{n+1} sent. A failed step writes the last valid state and throws.
    void run(Summary &summary, MechanicsLink *link = nullptr);
    MeshLifting &block() { return lifting; }

    /// One accepted step, as in ale.csv.
    struct StepRow
    {
      double       t, ejection_fraction, worst_quality, min_det_F;
      unsigned int newton, krylov;
      double       seconds; ///< the step's set-up and solve
    };
    const std::vector<StepRow> &history() const { return rows; }

  private:
    /// d_ALE at t; returns the Newton record. An inverted element or a failed solve throws.
    NewtonRecord solve_step(long step, double t);
    /// ale.csv, new or continued from `restart`.
    void         open_time_series(const CheckpointReader *restart);
    /// Everything the time loop continues from after `step`, for RunContext::end_of_step; a
    /// written one makes the next step rebuild the preconditioner, as the first step of a run
    /// restarted there does.
    std::unique_ptr<CheckpointWriter> checkpoint(long step);
    /// The state of the restart checkpoint; returns its step.
    long         read_checkpoint();
    void         write_row(double t, const NewtonRecord &record, const MeshQuality &q, double seconds);
    void         write_fields(double t, unsigned int index);
    void         summarise(Summary &summary, long steps) const;

    RunContext                                 &context;
    AleParameters                               p;
    std::string                                 output_dir;
    DistributedMesh                             mesh;
    SimplexSpace                                space;
    MeshLifting                                 lifting;
    CellMatrix                                  matrix;
    BlockLinearSolver                           linear;
    NewtonSolver                                newton;
    std::unique_ptr<CsvWriter>                  csv;
    FieldSeries                                 series;
    double                                      reference_volume = 0, reference_cavity = 0;
    std::vector<StepRow>                        rows;
    MeshQuality                                 worst;           ///< the worst quality over the run
    double                                      worst_time = 0;
    SolverCounts                                counts;
    bool                                        fresh_preconditioner = true; ///< at the next step
  };
} // namespace heart::ale
