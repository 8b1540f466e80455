#pragma once

#include "checkpoint.h"
#include "ale_link.h"
#include "circulation_flow_link.h"
#include "ep_link.h"
#include "cell_matrix.h"
#include "csv_writer.h"
#include "field_series.h"
#include "fluid_dynamics.h"
#include "fsi_interface.h"
#include "fsi_linear_solver.h"
#include "fsi_parameters.h"
#include "fsi_system.h"
#include "left_heart_beats.h"
#include "newton_solver.h"
#include "program.h"
#include "riis_valves.h"
#include "simplex_space.h"
#include "solid_mechanics.h"
#include "summary.h"

#include <memory>
#include <vector>

namespace heart::mechanics
{
  /// mechanics_fsi_solver with both blocks in one monolithic system (reference paper sec. 3.2):
  /// it owns the fluid block, the valves, the system, Newton and the time loop; the solid block
  /// is the program's. The step is the FSI part of the paper's step list (its sec. 3.1):
  /// receive d_ALE^{n+1} (lifted by ale_solver from d^n) and move the fluid mesh; move the
  /// valves; send Q^{n+1} to circulation_solver and take its p^{n+1} as the section pressures;
  /// take T_act^{n+1} from ep_solver; solve fluid and solid together; send d^{n+1}.
  class FsiDriver
  {
  public:
    FsiDriver(RunContext &context, const FluidParameters &fluid_parameters, const FsiParameters &parameters,
              const TetMesh &fluid_mesh, SolidMechanics &solid, const SolidParameters &solid_parameters);
    /// The partners of the time loop besides ale_solver, which moves the fluid mesh: any of
    /// circulation_solver (the section pressures) and ep_solver (the active tension).
    struct Partners
    {
      AleLink             &ale;
      CirculationFlowLink *circulation = nullptr;
      EpLink              *ep          = nullptr;
    };
    void run(Summary &summary, const Partners &partners);
    FluidDynamics &fluid_block() { return fluid; }

  private:
    /// The step's data from the partners: d_ALE^{n+1}, the valves, p^{n+1}, T_act^{n+1}.
    void receive_step_data(long step, double t, const Partners &partners);
    /// d^{n+1} to ale_solver and ep_solver.
    void send_wall(long step, const Partners &partners);
    /// One time step's Newton; a step that does not converge is an error naming it. Returns
    /// the Newton iterations and their GMRES ones, and counts both.
    std::pair<unsigned int, unsigned int> solve_step(long step);
    /// fsi.csv, new or continued from `restart`.
    void         open_time_series(const CheckpointReader *restart);
    /// Everything the time loop continues from after `step`, for RunContext::end_of_step; a
    /// written one makes the next step rebuild the preconditioner, as the first step of a run
    /// restarted there does.
    std::unique_ptr<CheckpointWriter> checkpoint(long step);
    /// The state of the restart checkpoint; returns its step.
    long         read_checkpoint();
    void         write_row(double t, unsigned int newton, unsigned int gmres, double seconds);
    void         write_fields(double t, unsigned int index);
    void summarise(Summary &summary, long steps) const;
    /// The wave's arrival at each station (when its radial displacement first reaches half of
    /// its largest value) and the speed of the least-squares line through them.
    void summarise_wave(Summary &summary) const;
    /// The wall's E and ν and the Moens–Korteweg speed they give.
    void summarise_moens_korteweg(Summary &summary) const;

    RunContext                        &context;
    FsiParameters                      p;
    std::map<unsigned int, bool>       circulation_sections; ///< id: is a vein inlet
    SolidParameters                    solid_p;
    DistributedMesh                    mesh;
    SimplexSpace                       space;
    FluidDynamics                      fluid;
    SolidMechanics                    &solid;
    FsiInterface                       sigma;
    FsiSystem                          system;
    CellMatrix                         jacobian;
    FsiLinearSolver                    linear;
    NewtonSolver                       newton;
    std::unique_ptr<RiisValves>        valves; ///< none without Valves
    std::unique_ptr<LeftHeartBeats>    beats;  ///< with the left heart's valves
    std::unique_ptr<CsvWriter>         csv;
    FieldSeries                        flow_series, wall_series;
    std::vector<double>                times;
    std::vector<std::vector<double>>   radial; ///< per station, over time [m]
    double                             initial_volume = 0, inflow_volume = 0;
    /// Over the run: the largest |ΔV| of the fluid domain, and of ΔV minus the net inflow [m^3].
    double                             largest_change = 0, largest_imbalance = 0;
    bool                               fresh_preconditioner = false; ///< at the next step
    SolverCounts                       counts;
  };
} // namespace heart::mechanics
