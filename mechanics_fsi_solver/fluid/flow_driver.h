#pragma once

#include "checkpoint.h"
#include "cell_matrix.h"
#include "circulation_flow_link.h"
#include "csv_writer.h"
#include "field_series.h"
#include "fluid_dynamics.h"
#include "fluid_linear_solver.h"
#include "newton_solver.h"
#include "program.h"
#include "left_heart_beats.h"
#include "riis_valves.h"
#include "simplex_space.h"
#include "summary.h"
#include "womersley_flow.h"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace heart::mechanics
{
  /// mechanics_fsi_solver with the fluid block alone: it owns the global system, Newton and the
  /// time loop; the block assembles into it. The time loop is the fluid's part of the
  /// reference paper's step list: move the mesh (d_ALE^{n+1}, u_ALE^{n+1}), move the valves,
  /// take the section pressures of t^{n+1}, solve the Navier–Stokes step, record.
  class FlowDriver
  {
  public:
    FlowDriver(RunContext &context, const FluidParameters &parameters, const TetMesh &mesh);
    /// The time loop; with a link, the section flows go to circulation_solver and the section
    /// pressures come from it at every step.
    void run(Summary &summary, CirculationFlowLink *circulation = nullptr);

  private:
    /// One time step's solution; returns the Newton iterations and counts both kinds.
    unsigned int solve_step(long step, double t);
    /// fluid.csv, new or continued from `restart`.
    void         open_time_series(const CheckpointReader *restart);
    /// Everything the time loop continues from after `step`, for RunContext::end_of_step; a
    /// written one makes the next step rebuild the preconditioner, as the first step of a run
    /// restarted there does.
    std::unique_ptr<CheckpointWriter> checkpoint(long step);
    /// The state of the restart checkpoint; returns its step.
    long         read_checkpoint();
    void         write_row(double t, unsigned int newton);
    void         write_fields(double t, unsigned int index);
    void         summarise(Summary &summary, long steps) const;
    /// The sections whose flow rate and mean pressure are recorded: every velocity and pressure boundary.
    std::vector<unsigned int> sections() const;

    RunContext                                 &context;
    FluidParameters                             p;
    DistributedMesh                             mesh;
    SimplexSpace                                space;
    FluidDynamics                               fluid;
    CellMatrix                                  jacobian;
    FluidLinearSolver                           linear;
    NewtonSolver                                newton;
    std::unique_ptr<RiisValves>                 valves; ///< none without Valves
    std::unique_ptr<LeftHeartBeats>             beats;  ///< with the left heart's valves
    std::unique_ptr<CsvWriter>                  csv;
    FieldSeries                                 series;
    std::vector<double>                         last_row;
    std::unique_ptr<dealii::Function<3>>        exact; ///< the Reference velocity, if any
    const WomersleyFlow                        *womersley = nullptr; ///< the same, when it is Womersley's
    double                                      largest_error = 0; ///< over the run, nodal [m/s]
    double                                      largest_l2    = 0; ///< over the run
    double                                      outflow_volume = 0; ///< ∫ Σ_sections Q dt [m^3]
    double                                      initial_volume = 0;
    bool                                        fresh_preconditioner = false; ///< at the next step
    SolverCounts                                counts;
  };
} // namespace heart::mechanics
