#pragma once

#include "case_valves.h"
#include "csv_writer.h"
#include "fluid_dynamics.h"
#include "field_series.h"
#include "riis_valve.h"
#include "valve_kinematics.h"
#include "valve_parameters.h"

#include <fstream>
#include <functional>
#include <optional>
#include <memory>
#include <string>
#include <vector>

namespace heart
{
  class CheckpointWriter;
  class CheckpointReader;
}

namespace heart::mechanics
{
  /// The valves of a flow (reference paper sec. 2.6 and appendix D, step "valves position" of
  /// its sec. 3.1): each valve's RIIS surface and its opening coefficient, driven by the mean
  /// pressures of the control volumes upstream and downstream of it. Opening and closing events
  /// go to the log and to valve_events.csv; the surfaces to ParaView.
  class RiisValves
  {
  public:
    /// The valves and control volumes of the case folder that the parameters name; a valve or
    /// control volume the case lacks is an InputError naming the key.
    RiisValves(MPI_Comm comm, const ValveParameters &parameters, const std::string &case_folder,
               const std::string &scene_file, const std::string &output_dir);

    /// Bad input before the run: a valve that crosses no cell of `fluid`, or a control volume
    /// that holds none of its blood, is an InputError naming the key. Then the resistive term
    /// of the valves as they stand goes into `fluid`; returns its band's cell count.
    unsigned long check_in(FluidDynamics &fluid, const std::string &scene_file) const;
    /// The step "valves position" of the reference paper's sec. 3.1: the control-volume
    /// pressures of the fluid's u^n open or close the valves, their surfaces follow the fluid's
    /// mesh, and the fluid's resistive term is rebuilt if a surface moved. Returns the log lines
    /// of the step's events.
    std::vector<std::string> step(double t, FluidDynamics &fluid);
    /// The fluid's resistive term for the valves as they stand (after a restore).
    void place_in(FluidDynamics &fluid) const;
    /// The control volumes' mean pressures in `fluid`, in the order of control_volumes() [Pa].
    std::vector<double> pressures_in(const FluidDynamics &fluid) const;

    const std::vector<CaseControlVolume> &control_volumes() const { return volumes; }
    /// A flow's CSV columns of pressures_in() and openings(): p_<volume>, c_<valve>.
    std::vector<CsvWriter::Column> columns() const;
    const std::vector<RiisValve>         &valves() const { return surfaces; }

    /// Step to t with the control volumes' mean pressures (in the order of control_volumes());
    /// `mesh_displacement` gives d_ALE at points of the reference domain (empty: a fixed mesh).
    /// Returns whether a surface moved (the resistive term must then be rebuilt).
    bool advance(double t, const std::vector<double> &pressures,
                 const std::function<std::vector<Point3>(const std::vector<Point3> &)> &mesh_displacement);
    /// The log lines of the events since the last call.
    std::vector<std::string> take_events() { return std::move(pending); }
    /// c_k of each valve at the last step, and its rate over that step [1/s].
    const std::vector<double> &openings() const { return c; }
    const std::vector<double> &opening_rates() const { return rates; }
    unsigned int               n_events() const { return events; }

    /// The valve surfaces at t, for ParaView (root writes; one .pvd per valve).
    void write(double t, unsigned int index);
    /// valve_events.csv, new or (with `restart`) cut back to its size at that checkpoint and
    /// continued; after restore(). The root's.
    void open_log(const CheckpointReader *restart);
    /// The valves' states, surfaces, event log size and series into a checkpoint, and back.
    void save(CheckpointWriter &out);
    void restore(const CheckpointReader &in);

  private:
    bool                                 root;
    std::vector<CaseControlVolume>       volumes;
    double                               band_tolerance; ///< of ε (ValveParameters)
    bool                                 valve_velocity; ///< u_Γ in the resistive term
    std::vector<RiisValve>               surfaces;
    std::vector<ValveKinematics>         kinematics;
    /// Per valve: its open times, if it is timed.
    std::vector<std::optional<ValveParameters::Timing>> timing;
    double                               timing_period;
    std::vector<std::pair<unsigned, unsigned>> upstream_downstream; ///< control-volume indices
    std::vector<double>                  c, rates;
    double                               last_t = 0;
    std::vector<std::unique_ptr<FieldSeries>> series;
    std::string                          log_file;
    std::ofstream                        log;
    std::vector<std::string>             pending;
    unsigned int                         events = 0;
  };
} // namespace heart::mechanics
