#pragma once

#include "beat_analysis.h"
#include "csv_writer.h"
#include "program.h"
#include "riis_valves.h"
#include "summary.h"

#include <memory>
#include <vector>

namespace heart::mechanics
{
  class LeftHeartBeats;

  /// The valves' part of a flow's CSV: the control volumes' pressures, the openings and, with
  /// the left heart's `beats`, the chambers' volumes. The row is collective and, with `beats`,
  /// also its step's sample.
  std::vector<CsvWriter::Column> valve_columns(const RiisValves &valves, const LeftHeartBeats *beats);
  std::vector<double> valve_row(double t, const FluidDynamics &fluid, const RiisValves &valves, LeftHeartBeats *beats);

  /// The heartbeat of the 3D left heart (the reference paper's Table 2): per step, the LV's
  /// volume of the fluid mesh, its control-volume pressure against the aorta's, the aortic
  /// section's flow and the valves' states; per beat, the indicators into heart_beats.csv; at
  /// the end, the last beat into summary.json and indicators.txt. The same BeatAnalysis as the
  /// 0D model's, so the two report alike.
  class LeftHeartBeats
  {
  public:
    /// Null unless the valves are the left heart's: MV and AV, with control volumes LV and AA.
    static std::unique_ptr<LeftHeartBeats> make(const RunContext &context, const RiisValves &valves);

    /// heart_beats.csv, new or continued from `restart` (after restore()).
    void open(const CheckpointReader *restart);
    /// The chambers' volume columns of the flow's CSV (V_LA, V_LV, V_AA).
    static std::vector<CsvWriter::Column> volume_columns();
    /// One step (collective): the chambers' 3D volumes of `fluid`'s mesh (its fluid subdomains),
    /// its aortic section's outward flow, the control volumes' `pressures` [Pa] and the valves'
    /// `openings` (in RiisValves's orders). Returns the volumes for volume_columns() [m^3].
    std::vector<double> add(double t, const FluidDynamics &fluid, const std::vector<double> &pressures,
                            const std::vector<double> &openings);
    void save(CheckpointWriter &out) const;
    void restore(const CheckpointReader &in);
    /// The last complete beat's indicators, and indicators.txt (none before the first beat ends).
    void summarise(Summary &summary) const;

  private:
    LeftHeartBeats(const RunContext &context, unsigned int LV, unsigned int AA, unsigned int MV, unsigned int AV);

    const RunContext           &context;
    unsigned int                LV, AA, MV, AV; ///< control-volume and valve indices
    BeatAnalysis                analysis;
    std::vector<BeatIndicators> done;
    std::unique_ptr<CsvWriter>  csv;
  };
} // namespace heart::mechanics
