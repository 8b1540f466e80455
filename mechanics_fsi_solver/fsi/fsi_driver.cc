#include "fsi_driver.h"

#include "checkpoint.h"

#include "errors.h"
#include "mesh_tags.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

namespace heart::mechanics
{
  namespace
  {
    NewtonSettings settings(const FsiParameters &p)
    {
      NewtonSettings s;
      s.max_iterations      = p.max_newton_iterations;
      s.tolerance           = p.newton_tolerance;
      s.increment_tolerance = 1e-12;
      s.linear_tolerance    = p.linear_tolerance;
      s.timer               = "fsi linear solve";
      return s;
    }

    FluidLinearSolver::VelocityPreconditioner velocity(const FluidParameters &p)
    {
      return p.velocity_amg ? FluidLinearSolver::VelocityPreconditioner::amg
                            : FluidLinearSolver::VelocityPreconditioner::ilu;
    }
  } // namespace

  FsiDriver::FsiDriver(RunContext &context, const FluidParameters &fluid_parameters, const FsiParameters &parameters,
                       const TetMesh &fluid_mesh, SolidMechanics &solid, const SolidParameters &solid_parameters)
    : context(context)
    , p(parameters)
    , circulation_sections(fluid_parameters.circulation_sections)
    , solid_p(solid_parameters)
    , mesh(context.comm, fluid_mesh)
    , space(mesh, 1, 4)
    , fluid(space, fluid_parameters, context.timers)
    , solid(solid)
    , sigma(space, fluid.cell_dofs(), solid.displacement_space(), solid.cell_dofs(), solid.fixed_dofs(), tags::sigma,
            fluid.time_step())
    , system(fluid, solid, sigma, context.timers)
    , jacobian(system.make_matrix())
    , linear(context.comm, jacobian, sigma, solid.owned_nodes(), p.coupling, velocity(fluid_parameters))
    , newton(system, jacobian, linear, system.system_vector(), settings(p), context.timers)
    , flow_series(context.comm, context.output_dir, "flow")
    , wall_series(context.comm, context.output_dir, "wall")
  {
    linear.add_low_rank(fluid.low_rank());
    std::vector<dealii::Point<3>> axis, wall;
    for (const double z : p.stations)
    {
      axis.emplace_back(0, 0, z);
      wall.emplace_back(p.tube_radius, 0, z);
    }
    if (!fluid_parameters.valves.names.empty())
    {
      valves = std::make_unique<RiisValves>(context.comm, fluid_parameters.valves, context.scene.case_folder,
                                            context.scene.file, context.output_dir);
      context.logger.info("valves: " + std::to_string(valves->check_in(fluid, context.scene.file)) +
                          " fluid cells in their band");
      beats = LeftHeartBeats::make(context, *valves);
    }
    fluid.track(axis);
    solid.track(wall);
    radial.resize(p.stations.size());
    context.logger.info("fsi: " + std::to_string(fluid.n_vertices()) + " fluid and " + std::to_string(solid.n_vertices()) +
                        " solid vertices, " + std::to_string(sigma.n_interface_vertices()) + " on Σ; " +
                        std::to_string(sigma.owned().size()) + " system rows");
  }

  void FsiDriver::run(Summary &summary, const Partners &partners)
  {
    const double dt      = context.scene.time_step;
    const long   n_steps = context.scene.n_steps();
    solid.start_time_stepping(dt);
    initial_volume = fluid.divergence_and_volume().second; // the reference domain's
    const long first = context.restart_step ? read_checkpoint() + 1 : 1;
    send_wall(first - 1, partners); // d^n
    if (!context.restart_step)
    {
      open_time_series(nullptr);
      write_fields(0, 0);
    }
    auto progress = context.make_progress(n_steps, n_steps * dt);
    for (long step = first; step <= n_steps; ++step)
    {
      const auto   start = std::chrono::steady_clock::now();
      const double t     = step * dt;
      coupling::set_current_step(step);
      receive_step_data(step, t, partners); // d_ALE^{n+1}, valves, p^{n+1}, T_act^{n+1}
      system.impose_kinematic_condition();
      const auto [newton_here, gmres] = solve_step(step); // u^{n+1}, p^{n+1}, d^{n+1}
      fluid.accept_step();
      solid.accept_step();
      if (step < n_steps)
        send_wall(step, partners); // d^{n+1}
      write_row(t, newton_here, unsigned(gmres), std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      if (step % context.scene.output_every == 0)
        write_fields(t, unsigned(step / context.scene.output_every));
      // A written checkpoint is continued with a fresh preconditioner: so is this run.
      fresh_preconditioner = context.end_of_step(step, checkpoint(step), step == n_steps);
      progress->update(step, t);
    }
    summarise(summary, n_steps);
    progress->finish("done");
  }

  void FsiDriver::receive_step_data(long step, double t, const Partners &partners)
  {
    // The waits are timed apart: EP and ALE run at the same time on d^n, and these two timers
    // are what their concurrency leaves of their cost in the step (docs/left_heart.md).
    {
      Timers::Scope scope(context.timers.section("coupling: waiting for d_ALE (ale_solver)"));
      fluid.set_mesh_displacement(partners.ale.receive_lifting(step)); // d_ALE^{n+1}, u_ALE^{n+1}
    }
    fluid.begin_step(t); // u^n, the prescribed section pressures of t^{n+1}
    if (valves)
      for (const std::string &line : valves->step(t, fluid)) // by the control-volume pressures of u^n
        context.logger.info(line);
    if (partners.circulation)
    {
      Timers::Scope scope(context.timers.section("coupling exchange"));
      partners.circulation->exchange(step, fluid, circulation_sections); // Q^{n+1} out, p^{n+1} in
    }
    if (partners.ep)
    {
      Timers::Scope scope(context.timers.section("coupling: waiting for T_act (ep_solver)"));
      partners.ep->receive_tension(step, solid); // T_act^{n+1}
    }
  }

  void FsiDriver::send_wall(long step, const Partners &partners)
  {
    Timers::Scope scope(context.timers.section("coupling: sending d"));
    partners.ale.send_wall(step, system.wall_at_fluid());
    if (partners.ep)
      partners.ep->send_displacement(step);
  }

  std::pair<unsigned int, unsigned int> FsiDriver::solve_step(long step)
  {
    double             reference = 0;
    const bool         fresh     = p.rebuild_every_step || fresh_preconditioner;
    const NewtonRecord record    = newton.solve(reference, [fresh](unsigned int it) { return fresh && it == 0; });
    fresh_preconditioner         = false;
    if (!record.converged)
      throw RunError("fsi: Newton did not converge in time step " + std::to_string(step) + " (t = " +
                     std::to_string(step * context.scene.time_step) + " s): " + record.history());
    unsigned int gmres = 0;
    for (const unsigned int k : record.linear_iterations)
      gmres += k;
    counts.newton += record.iterations();
    counts.krylov += gmres;
    return {record.iterations(), gmres};
  }

  std::unique_ptr<CheckpointWriter> FsiDriver::checkpoint(long step)
  {
    Timers::Scope     scope(context.timers.section("checkpoint"));
    auto              state = context.checkpoint_writer(step);
    CheckpointWriter &out   = *state;
    fluid.save(out);
    solid.save(out);
    if (valves)
      valves->save(out);
    if (beats)
      beats->save(out);
    flow_series.save(out);
    wall_series.save(out);
    save_csv_size(out, "fsi.csv", csv.get());
    counts.save(out, "fsi counts", linear.n_preconditioner_setups());
    out.add("fsi volumes", {inflow_volume, largest_change, largest_imbalance});
    // The stations' radial displacement over time, station after station, for the wave's speed.
    std::vector<double> history = times;
    for (const auto &r : radial)
      history.insert(history.end(), r.begin(), r.end());
    out.add("fsi station history", history);
    return state;
  }

  long FsiDriver::read_checkpoint()
  {
    const CheckpointReader in(context.comm, checkpoint_folder(context.output_dir), context.participant,
                              *context.restart_step);
    const double t = in.step() * context.scene.time_step;
    fluid.restore(in, t);
    solid.restore(in);
    if (valves)
    {
      valves->restore(in);
      valves->place_in(fluid);
    }
    if (beats)
      beats->restore(in);
    flow_series.restore(in);
    wall_series.restore(in);
    open_time_series(&in);
    counts.restore(in, "fsi counts");
    const std::vector<double> volumes = in.get("fsi volumes"), history = in.get("fsi station history");
    inflow_volume     = volumes.at(0);
    largest_change    = volumes.at(1);
    largest_imbalance = volumes.at(2);
    const std::size_t n = history.size() / (1 + radial.size());
    times.assign(history.begin(), history.begin() + n);
    for (std::size_t k = 0; k < radial.size(); ++k)
      radial[k].assign(history.begin() + (k + 1) * n, history.begin() + (k + 2) * n);
    context.logger.info("continuing from " + in.file() + " (step " + std::to_string(in.step()) + ")");
    return long(in.step());
  }

  void FsiDriver::open_time_series(const CheckpointReader *restart)
  {
    if (valves)
      valves->open_log(restart);
    if (beats)
      beats->open(restart);
    if (!context.logger.is_root())
      return;
    std::vector<CsvWriter::Column> columns = {{"t", "s"}};
    // Each station's column names its z in mm: dr_10mm, p_10mm.
    std::vector<std::string> at;
    for (const double z : p.stations)
    {
      std::ostringstream name;
      name << 1e3 * z << "mm";
      at.push_back(name.str());
    }
    for (const std::string &z : at)
      columns.push_back({"dr_" + z, "m"});
    for (const std::string &z : at)
      columns.push_back({"p_" + z, "Pa"});
    columns.insert(columns.end(), {{"Q_in", "m^3/s"}, {"Q_out", "m^3/s"}});
    if (!circulation_sections.empty())
      columns.insert(columns.end(), {{"p_in", "Pa"}, {"p_out", "Pa"}});
    if (valves)
      for (const CsvWriter::Column &c : valve_columns(*valves, beats.get()))
        columns.push_back(c);
    columns.insert(columns.end(), {{"fluid_volume_change", "m^3"},
                                   {"inflow_volume_to_last_step", "m^3"},
                                   {"newton_iterations", ""},
                                   {"gmres_iterations", ""},
                                   {"step_seconds", "s"}});
    csv = open_csv(context.output_dir, "fsi.csv", columns, restart);
  }

  void FsiDriver::write_row(double t, unsigned int newton_iterations, unsigned int gmres, double seconds)
  {
    // Collective parts first: every rank takes them.
    const std::vector<Point<3>> moved    = solid.deformed();
    const std::vector<double>   pressure = fluid.pressure_at_points();
    const double q_in = -fluid.flow_rate(tags::fluid_pv), q_out = fluid.flow_rate(tags::fluid_ao);
    std::vector<double> boundaries;
    if (!circulation_sections.empty())
      boundaries = {fluid.mean_pressure(tags::fluid_pv), fluid.mean_pressure(tags::fluid_ao)};
    if (valves)
    {
      const std::vector<double> part = valve_row(t, fluid, *valves, beats.get());
      boundaries.insert(boundaries.end(), part.begin(), part.end());
    }
    // The mesh of this step holds the wall of the last one (d_ALE^{n+1} lifts d^n): its volume
    // change is the net inflow up to the last step.
    const double change = fluid.divergence_and_volume().second - initial_volume;
    largest_change      = std::max(largest_change, std::abs(change));
    largest_imbalance   = std::max(largest_imbalance, std::abs(change - inflow_volume));
    const double lagged = inflow_volume;
    inflow_volume += context.scene.time_step * (q_in - q_out);
    times.push_back(t);
    for (std::size_t k = 0; k < p.stations.size(); ++k)
      radial[k].push_back(std::hypot(moved[k][0], moved[k][1]) - p.tube_radius);
    if (!csv)
      return;
    std::vector<double> row = {t};
    for (const auto &r : radial)
      row.push_back(r.back());
    row.insert(row.end(), pressure.begin(), pressure.end());
    row.insert(row.end(), {q_in, q_out});
    row.insert(row.end(), boundaries.begin(), boundaries.end());
    row.insert(row.end(), {change, lagged, double(newton_iterations), double(gmres), seconds});
    csv->write_row(row);
    csv->flush();
  }

  void FsiDriver::write_fields(double t, unsigned int index)
  {
    Timers::Scope scope(context.timers.section("output"));
    flow_series.add(t, fluid.write(flow_series.directory(), "flow", index, t));
    if (valves)
      valves->write(t, index);
    wall_series.add(t, solid.write(wall_series.directory(), "wall", index, t));
  }

  void FsiDriver::summarise(Summary &summary, long steps) const
  {
    const unsigned long newton_total = counts.newton, gmres_total = counts.krylov;
    summary.add("time_steps", double(steps));
    summary.add("newton_iterations_per_step", steps ? double(newton_total) / steps : 0.0);
    summary.add("gmres_iterations_per_newton", newton_total ? double(gmres_total) / newton_total : 0.0);
    summary.add("preconditioner_setups", double(counts.setups(linear.n_preconditioner_setups())));
    summary.add("fluid_vertices", double(fluid.n_vertices()));
    summary.add("solid_vertices", double(solid.n_vertices()));
    summary.add("fluid_volume_initial_m3", initial_volume);
    summary.add("largest_fluid_volume_change_m3", largest_change);
    summary.add("volume_balance_relative", largest_change > 0 ? largest_imbalance / largest_change : 0.0);
    if (valves)
      summary.add("valve_events", double(valves->n_events()));
    if (beats)
      beats->summarise(summary);
    summarise_wave(summary);
    if (p.wall_thickness > 0)
      summarise_moens_korteweg(summary);
  }

  void FsiDriver::summarise_wave(Summary &summary) const
  {
    // Arrival times: the first time each station's wall moves out by half of its largest value.
    // Only stations the wave has passed: their displacement has peaked before the end.
    std::vector<double> z, arrival;
    for (std::size_t k = 0; k < radial.size() && !times.empty(); ++k)
    {
      const auto   top  = std::max_element(radial[k].begin(), radial[k].end());
      const double peak = *top;
      if (!(peak > 0) || top + 1 == radial[k].end())
        continue;
      const auto it = std::find_if(radial[k].begin(), radial[k].end(), [&](double r) { return r >= 0.5 * peak; });
      const std::size_t i = std::size_t(it - radial[k].begin());
      // Linear interpolation between the samples either side of the crossing.
      double time = times[i];
      if (i > 0)
        time = times[i - 1] + (times[i] - times[i - 1]) * (0.5 * peak - radial[k][i - 1]) / (radial[k][i] - radial[k][i - 1]);
      z.push_back(p.stations[k]);
      arrival.push_back(time);
      summary.add("arrival_" + std::to_string(k) + "_ms", 1e3 * time);
      summary.add("peak_radial_" + std::to_string(k) + "_um", 1e6 * peak);
    }
    if (z.size() >= 2)
    {
      const double n = double(z.size()), mt = std::accumulate(arrival.begin(), arrival.end(), 0.0) / n,
                   mz = std::accumulate(z.begin(), z.end(), 0.0) / n;
      double stt = 0, stz = 0;
      for (std::size_t k = 0; k < z.size(); ++k)
      {
        stt += (arrival[k] - mt) * (arrival[k] - mt);
        stz += (arrival[k] - mt) * (z[k] - mz);
      }
      if (stt > 0)
        summary.add("wave_speed_m_s", stz / stt);
    }
  }

  void FsiDriver::summarise_moens_korteweg(Summary &summary) const
  {
    // The wall's small-strain E and ν from its neo-Hookean μ and κ; Moens–Korteweg with the
    // thin-wall correction 1 / (1 - ν²) (docs/benchmarks.md section 4).
    const double mu = solid_p.aorta_mu, kappa = solid_p.aorta_kappa;
    const double E = 9 * kappa * mu / (3 * kappa + mu), nu = (3 * kappa - 2 * mu) / (2 * (3 * kappa + mu));
    summary.add("wall_E_Pa", E);
    summary.add("wall_nu", nu);
    summary.add("moens_korteweg_m_s",
                std::sqrt(E * p.wall_thickness / (2 * fluid.density() * p.tube_radius * (1 - nu * nu))));
  }
} // namespace heart::mechanics
