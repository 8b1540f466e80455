#include "flow_driver.h"

#include "checkpoint.h"

#include "errors.h"

#include <functional>
#include <sstream>

namespace heart::mechanics
{
  namespace
  {
    NewtonSettings settings(const FluidParameters &p)
    {
      NewtonSettings s;
      s.max_iterations         = p.max_newton_iterations;
      s.tolerance              = p.newton_tolerance;
      s.increment_tolerance    = 1e-12; // round-off of the solution
      s.linear_tolerance       = p.linear_tolerance;
      s.linear                 = !p.element.newton; // the semi-implicit step: one solve
      s.jacobian_with_residual = false;
      s.timer                  = "fluid linear solve";
      return s;
    }
  } // namespace

  FlowDriver::FlowDriver(RunContext &context, const FluidParameters &parameters, const TetMesh &fluid_mesh)
    : context(context)
    , p(parameters)
    , mesh(context.comm, fluid_mesh)
    , space(mesh, 1, 4)
    , fluid(space, p, context.timers)
    , jacobian(context.comm, space.owned(), fluid.cell_dofs(), fluid.dofs_per_cell(), 4)
    , linear(context.comm, jacobian,
             p.velocity_amg ? FluidLinearSolver::VelocityPreconditioner::amg : FluidLinearSolver::VelocityPreconditioner::ilu)
    , newton(fluid, jacobian, linear, space.owned_vector(), settings(p), context.timers)
    , series(context.comm, context.output_dir, "flow")
  {
    linear.add_low_rank(fluid.low_rank());
    fluid.track(p.pressure_points);
    if (p.reference_velocity == "womersley")
    {
      auto flow = std::make_unique<WomersleyFlow>(p.womersley_gradient, p.womersley_omega, p.womersley_radius,
                                                  p.element.density, p.element.viscosity);
      context.logger.info("Womersley number alpha = " + std::to_string(flow->womersley_number()));
      womersley = flow.get();
      exact     = std::move(flow);
    }
    else if (!p.reference_velocity.empty())
    {
      auto parsed = std::make_unique<dealii::FunctionParser<3>>(3);
      parsed->initialize("x,y,z,t", p.reference_velocity, {}, true);
      exact = std::move(parsed);
    }
    if (p.initial_reference)
      fluid.set_velocity(*exact);
    initial_volume = fluid.divergence_and_volume().second;
    if (!p.valves.names.empty())
    {
      valves = std::make_unique<RiisValves>(context.comm, p.valves, context.scene.case_folder, context.scene.file,
                                            context.output_dir);
      context.logger.info("valves: " + std::to_string(valves->check_in(fluid, context.scene.file)) +
                          " fluid cells in their band");  beats = LeftHeartBeats::make(context, *valves);
    }
    context.logger.info("fluid: " + std::to_string(fluid.n_vertices()) + " vertices, " +
                        std::to_string(space.n_dofs()) + " P1-P1 DoFs, " +
                        (p.element.newton ? "Newton" : "semi-implicit") + " BDF1");
  }

  std::vector<unsigned int> FlowDriver::sections() const
  {
    std::vector<unsigned int> ids = p.velocity_boundaries;
    for (const auto &[id, expression] : p.pressure_boundaries)
      ids.push_back(id);
    return ids;
  }

  void FlowDriver::run(Summary &summary, CirculationFlowLink *circulation)
  {
    const double  dt = context.scene.time_step;
    const long    n  = context.scene.n_steps();
    const long    first = context.restart_step ? read_checkpoint() + 1 : 1;
    if (!context.restart_step)
    {
      open_time_series(nullptr);
      write_fields(0, 0);
    }
    auto progress = context.make_progress(n, n * dt);
    for (long step = first; step <= n; ++step)
    {
      const double t = step * dt;
      fluid.begin_step(t); // d_ALE^{n+1}, u_ALE^{n+1}, p_N(t^{n+1}), Dirichlet data
      if (valves)
        for (const std::string &line : valves->step(t, fluid)) // by the control-volume pressures of u^n
          context.logger.info(line);
      if (circulation)
      {
        Timers::Scope scope(context.timers.section("coupling exchange"));
        circulation->exchange(step, fluid, p.circulation_sections); // Q^{n+1} out, p^{n+1} in
      }
      const unsigned int iterations = solve_step(step, t);
      write_row(t, iterations); // before u^n moves on: the force's residual needs it
      fluid.accept_step();
      if (step % context.scene.output_every == 0)
        write_fields(t, unsigned(step / context.scene.output_every));
      // A written checkpoint is continued with a fresh preconditioner: so is this run.
      fresh_preconditioner = context.end_of_step(step, checkpoint(step), step == n);
      progress->update(step, t);
    }
    progress->finish("done");
    if (n > 0)
      summarise(summary, n);
  }

  std::unique_ptr<CheckpointWriter> FlowDriver::checkpoint(long step)
  {
    Timers::Scope     scope(context.timers.section("checkpoint"));
    auto              state = context.checkpoint_writer(step);
    CheckpointWriter &out   = *state;
    fluid.save(out);
    if (valves)
      valves->save(out);
    if (beats)
      beats->save(out);
    series.save(out);
    save_csv_size(out, "fluid.csv", csv.get());
    counts.save(out, "fluid counts", linear.n_preconditioner_setups());
    out.add("fluid run figures", {largest_error, largest_l2, outflow_volume});
    out.add("fluid last row", last_row);
    return state;
  }

  long FlowDriver::read_checkpoint()
  {
    const CheckpointReader in(context.comm, checkpoint_folder(context.output_dir), context.participant,
                              *context.restart_step);
    fluid.restore(in, in.step() * context.scene.time_step);
    if (valves)
    {
      valves->restore(in);
      valves->place_in(fluid);
    }
    if (beats)
      beats->restore(in);
    series.restore(in);
    open_time_series(&in);
    counts.restore(in, "fluid counts");
    const std::vector<double> figures = in.get("fluid run figures");
    largest_error     = figures.at(0);
    largest_l2        = figures.at(1);
    outflow_volume    = figures.at(2);
    last_row          = in.get("fluid last row");
    context.logger.info("continuing from " + in.file() + " (step " + std::to_string(in.step()) + ")");
    return long(in.step());
  }

  unsigned int FlowDriver::solve_step(long step, double t)
  {
    double             reference = 0;
    const NewtonRecord record    = newton.solve(reference, [this](unsigned int it) {
      return p.rebuild == FluidParameters::Rebuild::iteration ||
             ((p.rebuild == FluidParameters::Rebuild::step || fresh_preconditioner) && it == 0);
    });
    fresh_preconditioner = false;
    for (const unsigned int k : record.linear_iterations)
      counts.krylov += k;
    if (!record.converged)
    {
      std::ostringstream why;
      why << "fluid: Newton did not converge in time step " << step << " (t = " << t << " s): " << record.history();
      throw RunError(why.str());
    }
    counts.newton += record.iterations();
    return record.iterations();
  }

  void FlowDriver::open_time_series(const CheckpointReader *restart)
  {
    if (valves)
      valves->open_log(restart);
    if (beats)
      beats->open(restart);
    if (!context.logger.is_root())
      return;
    std::vector<CsvWriter::Column> columns = {{"t", "s"}};
    for (const unsigned int id : sections())
    {
      columns.push_back({"Q_" + std::to_string(id), "m^3/s"});
      columns.push_back({"p_" + std::to_string(id), "Pa"});
    }
    if (p.force_boundary >= 0)
      columns.insert(columns.end(), {{"F_x", "N"}, {"F_y", "N"}, {"F_z", "N"}, {"c_D", ""}, {"c_L", ""}});
    for (std::size_t k = 0; k < p.pressure_points.size(); ++k)
      columns.push_back({"p_point" + std::to_string(k), "Pa"});
    if (exact)
      columns.insert(columns.end(), {{"velocity_error_L2", "m^2.5/s"}, {"velocity_error_max", "m/s"}});
    if (womersley)
      columns.push_back({"Q_exact", "m^3/s"});
    if (valves)
      for (const CsvWriter::Column &c : valve_columns(*valves, beats.get()))
        columns.push_back(c);
    columns.insert(columns.end(), {{"divergence_L1", "m^3/s"}, {"volume", "m^3"}, {"volume_balance", "m^3"},
                                   {"newton_iterations", ""}});
    csv = open_csv(context.output_dir, "fluid.csv", columns, restart);
  }

  void FlowDriver::write_row(double t, unsigned int newton)
  {
    Timers::Scope       scope(context.timers.section("fluid derived quantities"));
    std::vector<double> row = {t};
    for (const unsigned int id : sections())
      row.insert(row.end(), {fluid.flow_rate(id), fluid.mean_pressure(id)});
    if (p.force_boundary >= 0)
    {
      const auto F = fluid.force();
      // The DFG channel's drag is along x and its lift along y.
      row.insert(row.end(), {F[0], F[1], F[2], F[0] / p.force_scale, F[1] / p.force_scale});
    }
    for (const double value : fluid.pressure_at_points())
      row.push_back(value);
    if (exact)
    {
      const auto [l2, largest] = fluid.velocity_error(*exact);
      largest_error            = std::max(largest_error, largest);
      largest_l2               = std::max(largest_l2, l2);
      row.insert(row.end(), {l2, largest});
    }
    if (womersley)
      row.push_back(womersley->flow_rate(t));
    if (valves)
    {
      const std::vector<double> part = valve_row(t, fluid, *valves, beats.get());
      row.insert(row.end(), part.begin(), part.end());
    }
    const auto [divergence, volume] = fluid.divergence_and_volume();
    // The blood's balance: the domain's volume change plus what left through the sections.
    for (const unsigned int id : sections())
      outflow_volume += fluid.flow_rate(id) * context.scene.time_step;
    row.insert(row.end(), {divergence, volume, volume - initial_volume + outflow_volume, double(newton)});
    last_row = row;
    if (csv)
      csv->write_row(row);
  }

  void FlowDriver::write_fields(double t, unsigned int index)
  {
    series.add(t, fluid.write(series.directory(), "flow", index, t));
    if (valves)
      valves->write(t, index);
  }

  void FlowDriver::summarise(Summary &summary, long steps) const
  {
    const unsigned long newton = counts.newton, gmres = counts.krylov;
    summary.add("fluid_vertices", double(fluid.n_vertices()));
    summary.add("fluid_dofs", double(space.n_dofs()));
    summary.add("time_steps", double(steps));
    summary.add("newton_iterations_per_step", steps > 0 ? double(newton) / steps : 0.0);
    summary.add("gmres_iterations_per_newton", newton > 0 ? double(gmres) / newton : 0.0);
    summary.add("preconditioner_setups", double(counts.setups(linear.n_preconditioner_setups())));
    std::size_t column = 1;
    for (const unsigned int id : sections())
    {
      summary.add("Q_" + std::to_string(id) + "_m3_per_s", last_row[column++]);
      summary.add("p_" + std::to_string(id) + "_Pa", last_row[column++]);
    }
    if (p.force_boundary >= 0)
    {
      summary.add("c_D", last_row[column + 3]);
      summary.add("c_L", last_row[column + 4]);
      column += 5;
    }
    for (std::size_t k = 0; k < p.pressure_points.size(); ++k)
      summary.add("p_point" + std::to_string(k) + "_Pa", last_row[column++]);
    if (p.pressure_points.size() == 2)
      summary.add("delta_p_Pa", last_row[column - 2] - last_row[column - 1]);
    if (exact)
    {
      summary.add("velocity_error_L2", last_row[column++]);
      summary.add("velocity_error_max_m_per_s", last_row[column++]);
      summary.add("velocity_error_max_over_run_m_per_s", largest_error);
      summary.add("velocity_error_L2_max_over_run", largest_l2);
    }
    if (womersley)
      summary.add("Q_exact_m3_per_s", last_row[column++]);
    if (valves)
    {
      column += valve_columns(*valves, beats.get()).size();
      summary.add("valve_events", double(valves->n_events()));
    }
    if (beats)
      beats->summarise(summary);
    summary.add("divergence_L1_m3_per_s", last_row[column]);
    // The blood's balance over the run, relative to the domain's volume.
    summary.add("volume_balance_relative", last_row[column + 2] / last_row[column + 1]);
  }
} // namespace heart::mechanics
