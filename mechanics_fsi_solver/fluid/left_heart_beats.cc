#include "left_heart_beats.h"

#include "checkpoint.h"
#include "mesh_tags.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

namespace heart::mechanics
{
  namespace
  {
    template <typename T, typename Name>
    std::optional<unsigned int> index_of(const std::vector<T> &items, const std::string &wanted, Name name)
    {
      for (unsigned int k = 0; k < items.size(); ++k)
        if (name(items[k]) == wanted)
          return k;
      return std::nullopt;
    }
  } // namespace

  std::vector<CsvWriter::Column> valve_columns(const RiisValves &valves, const LeftHeartBeats *beats)
  {
    std::vector<CsvWriter::Column> columns = valves.columns();
    if (beats)
      for (const CsvWriter::Column &c : LeftHeartBeats::volume_columns())
        columns.push_back(c);
    return columns;
  }

  std::vector<double> valve_row(double t, const FluidDynamics &fluid, const RiisValves &valves, LeftHeartBeats *beats)
  {
    const std::vector<double> pressures = valves.pressures_in(fluid);
    std::vector<double>       row       = pressures;
    row.insert(row.end(), valves.openings().begin(), valves.openings().end());
    if (beats)
    {
      const std::vector<double> chambers = beats->add(t, fluid, pressures, valves.openings());
      row.insert(row.end(), chambers.begin(), chambers.end());
    }
    return row;
  }

  std::unique_ptr<LeftHeartBeats> LeftHeartBeats::make(const RunContext &context, const RiisValves &valves)
  {
    const auto volume = [](const CaseControlVolume &v) { return v.name; };
    const auto valve  = [](const RiisValve &v) { return v.name(); };
    const auto LV = index_of(valves.control_volumes(), "LV", volume), AA = index_of(valves.control_volumes(), "AA", volume);
    const auto MV = index_of(valves.valves(), "MV", valve), AV = index_of(valves.valves(), "AV", valve);
    if (!LV || !AA || !MV || !AV)
      return nullptr;
    return std::unique_ptr<LeftHeartBeats>(new LeftHeartBeats(context, *LV, *AA, *MV, *AV));
  }

  LeftHeartBeats::LeftHeartBeats(const RunContext &context, unsigned int LV, unsigned int AA, unsigned int MV,
                                 unsigned int AV)
    : context(context)
    , LV(LV)
    , AA(AA)
    , MV(MV)
    , AV(AV)
    , analysis(context.scene.heartbeat_period(), context.scene.time_step)
  {}

  void LeftHeartBeats::open(const CheckpointReader *restart)
  {
    if (!context.logger.is_root())
      return;
    std::vector<CsvWriter::Column> columns;
    for (const auto &[name, unit] : BeatIndicators::columns())
      columns.push_back({name, unit});
    csv = open_csv(context.output_dir, "heart_beats.csv", columns, restart);
  }

  std::vector<CsvWriter::Column> LeftHeartBeats::volume_columns()
  {
    return {{"V_LA", "m^3"}, {"V_LV", "m^3"}, {"V_AA", "m^3"}};
  }

  std::vector<double> LeftHeartBeats::add(double t, const FluidDynamics &fluid, const std::vector<double> &pressures,
                                          const std::vector<double> &openings)
  {
    constexpr double mmHg = 133.322387415, mL = 1e-6;
    const double     none = std::numeric_limits<double>::quiet_NaN(); // the RV and the 0D blood are not here
    const std::vector<double> volumes = fluid.volumes_of({tags::fluid_la, tags::fluid_lv, tags::fluid_aa});
    const double              Q_AV    = fluid.flow_rate(tags::fluid_ao);
    // A valve is open from its first opening step until it has closed again: c > 0.
    const auto b = analysis.add_sample({t, volumes[1] / mL, none, pressures[LV] / mmHg, pressures[AA] / mmHg,
                                        Q_AV / mL, openings[MV] > 0, openings[AV] > 0, none});
    if (!b)
      return volumes;
    done.push_back(*b);
    if (csv)
    {
      csv->write_row(b->values());
      csv->flush();
    }
    std::ostringstream line;
    line << "beat " << b->beat << " (3D): EDV " << b->EDV << " mL, ESV " << b->ESV << " mL, EF " << b->EF
         << " %, max p_LV " << b->p_LV_max << " mmHg, Q_AV max " << b->Q_AV_max << " mL/s";
    context.logger.info(line.str());
    return volumes;
  }

  void LeftHeartBeats::save(CheckpointWriter &out) const
  {
    out.add_record("heart beat analysis", std::vector<BeatAnalysis>{analysis});
    out.add_record("heart beats", done);
    save_csv_size(out, "heart_beats.csv", csv.get());
  }

  void LeftHeartBeats::restore(const CheckpointReader &in)
  {
    in.get_record("heart beat analysis", analysis);
    done = in.get_records<BeatIndicators>("heart beats");
  }

  void LeftHeartBeats::summarise(Summary &summary) const
  {
    summary.add("heart_beats", double(done.size()));
    if (done.empty())
      return;
    done.back().add_to(summary);
    if (done.size() >= 2)
      summary.add("EDV_ESV_beat_to_beat_change_relative",
                  std::max(std::abs(done.back().EDV - done[done.size() - 2].EDV) / done[done.size() - 2].EDV,
                           std::abs(done.back().ESV - done[done.size() - 2].ESV) / done[done.size() - 2].ESV));
    if (context.logger.is_root())
      write_indicator_table(context.output_dir + "/indicators.txt", done.back(), done.size());
  }
} // namespace heart::mechanics
