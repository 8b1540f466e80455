#include "riis_valves.h"

#include "checkpoint.h"

#include "errors.h"

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <filesystem>
#include <sstream>

namespace heart::mechanics
{
  RiisValves::RiisValves(MPI_Comm comm, const ValveParameters &p, const std::string &case_folder,
                         const std::string &scene_file, const std::string &output_dir)
    : root(dealii::Utilities::MPI::this_mpi_process(comm) == 0)
    , volumes(read_control_volumes(case_folder))
    , band_tolerance(p.band_tolerance)
    , valve_velocity(p.valve_velocity)
    , timing_period(p.timing_period)
  {
    const std::vector<CaseValve> available = read_case_valves(case_folder);
    auto                         volume    = [&](const std::string &name, const std::string &valve) {
      const auto it = std::find_if(volumes.begin(), volumes.end(), [&](const auto &v) { return v.name == name; });
      if (it == volumes.end())
        throw InputError(scene_file, "Mechanics/Fluid/Valves/Control volumes", name,
                         "the case folder " + case_folder + " has no such control volume (control_volumes.csv), "
                         "asked for the valve " + valve);
      return unsigned(it - volumes.begin());
    };
    for (const std::string &name : p.names)
    {
      const auto it = std::find_if(available.begin(), available.end(), [&](const auto &v) { return v.name == name; });
      if (it == available.end())
        throw InputError(scene_file, "Mechanics/Fluid/Valves/Valves", name,
                         "the case folder " + case_folder + " has no such valve (valves.csv)");
      surfaces.emplace_back(*it, p.riis);
      // Every valve starts closed (or as it is held); the first steps' pressure jumps open the
      // ones the flow asks to be open.
      const bool open = p.state == ValveParameters::State::open;
      kinematics.emplace_back(p.kinematics.at(name), open);
      const auto timed = p.timing.find(name);
      timing.push_back(timed == p.timing.end() ? std::nullopt : std::optional(timed->second));
      if (p.state == ValveParameters::State::open || p.state == ValveParameters::State::closed)
        kinematics.back().hold(open);
      upstream_downstream.emplace_back(volume(p.control_volumes.at(name).first, name),
                                       volume(p.control_volumes.at(name).second, name));
      c.push_back(open ? 1.0 : 0.0);
      rates.push_back(0);
      if (open)
        surfaces.back().move(1.0, {});
      series.push_back(std::make_unique<FieldSeries>(comm, output_dir, "valve_" + name));
    }
    log_file = output_dir + "/valve_events.csv";
  }

  void RiisValves::open_log(const CheckpointReader *restart)
  {
    if (!root || surfaces.empty())
      return;
    if (!restart)
    {
      log.open(log_file);
      log << "t [s],valve,event,pressure_jump [Pa]\n";
      return;
    }
    // The events after the checkpoint are logged again.
    std::filesystem::resize_file(log_file, std::uintmax_t(restart->get("valve log bytes").at(0)));
    log.open(log_file, std::ios::app);
  }

  unsigned long RiisValves::check_in(FluidDynamics &fluid, const std::string &scene_file) const
  {
    for (const RiisValve &valve : surfaces)
      if (fluid.update_valve_band({valve}) == 0)
        throw InputError(scene_file, "Mechanics/Fluid/Valves/Valves", valve.name(),
                         "the valve surface does not cross the fluid domain (no cell within its half-thickness)");
    for (const CaseControlVolume &v : volumes)
      try
      {
        fluid.mean_pressure_in(v);
      }
      catch (const RunError &)
      {
        throw InputError(scene_file, "Mechanics/Fluid/Valves/Control volumes", v.name,
                         "the control volume holds no blood (control_volumes.csv of the case folder)");
      }
    return fluid.update_valve_band(surfaces);
  }

  std::vector<CsvWriter::Column> RiisValves::columns() const
  {
    std::vector<CsvWriter::Column> columns;
    for (const CaseControlVolume &v : volumes)
      columns.push_back({"p_" + v.name, "Pa"});
    for (const RiisValve &v : surfaces)
      columns.push_back({"c_" + v.name(), ""});
    return columns;
  }

  std::vector<double> RiisValves::pressures_in(const FluidDynamics &fluid) const
  {
    std::vector<double> pressures;
    for (const CaseControlVolume &v : volumes)
      pressures.push_back(fluid.mean_pressure_in(v));
    return pressures;
  }

  void RiisValves::place_in(FluidDynamics &fluid) const
  {
    fluid.update_valve_band(surfaces, valve_velocity ? rates : std::vector<double>());
  }

  std::vector<std::string> RiisValves::step(double t, FluidDynamics &fluid)
  {
    // The valves follow the fluid domain (reference paper appendix D).
    std::function<std::vector<Point3>(const std::vector<Point3> &)> follow;
    if (fluid.moving_mesh())
      follow = [&fluid](const std::vector<Point3> &X) { return fluid.mesh_displacement_at(X); };
    if (advance(t, pressures_in(fluid), follow))
      place_in(fluid);
    return take_events();
  }

  bool RiisValves::advance(double t, const std::vector<double> &pressures,
                           const std::function<std::vector<Point3>(const std::vector<Point3> &)> &mesh_displacement)
  {
    bool moved = false;
    for (std::size_t k = 0; k < surfaces.size(); ++k)
    {
      const auto [up, down] = upstream_downstream[k];
      const double jump     = pressures[up] - pressures[down];
      // A timed valve is asked by the clock; the log still gives the pressure jump.
      const double asked    = !timing[k] ? jump : timing[k]->open_at(t, timing_period) ? 1.0 : -1.0;
      if (const auto event = kinematics[k].update(t, asked))
      {
        std::ostringstream line;
        line << surfaces[k].name() << (event->opens ? " opens" : " closes") << " at t = " << t << " s (p_"
             << volumes[up].name << " - p_" << volumes[down].name << " = " << jump << " Pa)";
        pending.push_back(line.str());
        ++events;
        if (log)
          log << t << "," << surfaces[k].name() << "," << (event->opens ? "opens" : "closes") << "," << jump << std::endl;
      }
      const double now  = kinematics[k].opening(t);
      const double rate = (now - c[k]) / (t - last_t);
      // A valve that stops leaves its velocity behind: its band is rebuilt once more.
      moved    = moved || (rates[k] != 0 && rate == 0);
      rates[k] = rate;
      if (now == c[k] && !mesh_displacement)
        continue;
      const std::vector<Point3> d = mesh_displacement ? mesh_displacement(surfaces[k].closed_vertices()) : std::vector<Point3>();
      // A surface that moved less than the band tolerance keeps its band (its φ is then off by
      // at most that distance); a change of c always moves it.
      if (now == c[k] && surfaces[k].distance_to(now, d) <= band_tolerance * surfaces[k].parameters().half_thickness)
        continue;
      c[k] = now;
      surfaces[k].move(c[k], d);
      moved = true;
    }
    last_t = t;
    return moved;
  }

  void RiisValves::write(double t, unsigned int index)
  {
    for (std::size_t k = 0; k < surfaces.size(); ++k)
    {
      const std::string file = "valve_" + surfaces[k].name() + "_" + std::to_string(index) + ".vtu";
      if (root)
      {
        const TriangleSurface surface = surfaces[k].surface();
        write_surface_vtu(surface.vertices, surface.triangles, {}, series[k]->directory() + "/" + file);
      }
      series[k]->add(t, file);
    }
  }

  void RiisValves::save(CheckpointWriter &out)
  {
    out.add("valve openings", c);
    out.add("valve opening rates", rates);
    out.add("valve clock and events", {last_t, double(events)});
    out.add("valve log bytes", {log.is_open() ? double(log.tellp()) : 0.0});
    for (std::size_t k = 0; k < surfaces.size(); ++k)
    {
      out.add_record("valve " + surfaces[k].name() + " kinematics", std::vector<ValveKinematics>{kinematics[k]});
      out.add_record("valve " + surfaces[k].name() + " surface", surfaces[k].current_vertices());
      series[k]->save(out);
    }
  }

  void RiisValves::restore(const CheckpointReader &in)
  {
    c = in.get("valve openings");
    if (c.size() != surfaces.size())
      throw RunError(in.file() + ": " + std::to_string(c.size()) + " valves, the scene has " +
                     std::to_string(surfaces.size()));
    rates                      = in.get("valve opening rates");
    const std::vector<double> clock = in.get("valve clock and events");
    last_t                     = clock.at(0);
    events                     = unsigned(clock.at(1));
    for (std::size_t k = 0; k < surfaces.size(); ++k)
    {
      in.get_record("valve " + surfaces[k].name() + " kinematics", kinematics[k]);
      surfaces[k].place(in.get_records<Point3>("valve " + surfaces[k].name() + " surface"));
      series[k]->restore(in);
    }
  }
} // namespace heart::mechanics
