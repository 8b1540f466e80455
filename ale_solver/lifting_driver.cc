#include "lifting_driver.h"

#include "checkpoint.h"

#include "errors.h"

#include <chrono>
#include <sstream>

namespace heart::ale
{
  namespace
  {
    NewtonSettings settings(const AleParameters &p)
    {
      NewtonSettings s;
      s.max_iterations      = p.max_newton_iterations;
      s.tolerance           = p.newton_tolerance;
      s.increment_tolerance = 1e-12; // round-off of d_ALE
      // Newton reaches about 3 times the residual's round-off (docs/ale.md): 10 times it is
      // converged, whatever the step's tolerance relative to its own first residual asks.
      s.round_off_factor    = 10;
      s.linear_tolerance    = p.linear_tolerance;
      s.linear              = p.choice.linear(); // one solve
      s.timer               = "ale linear solve";
      s.backtracking        = 10; // a full Newton step can invert cells near the moving wall
      return s;
    }
  } // namespace

  LiftingDriver::LiftingDriver(RunContext &context, const AleParameters &parameters, const TetMesh &fluid_mesh,
                               const std::string &output_dir)
    : context(context)
    , p(parameters)
    , output_dir(output_dir)
    , mesh(context.comm, fluid_mesh)
    , space(mesh, 1, 3)
    , lifting(space, p, context.timers)
    , matrix(context.comm, space.owned(), lifting.cell_dofs(), 12, 3)
    , linear(context.comm, matrix, lifting.owned_nodes(),
             lifting.linear() ? BlockLinearSolver::Method::cg_amg : BlockLinearSolver::Method::amg, "ale")
    , newton(lifting, matrix, linear, space.owned_vector(), settings(p), context.timers)
    , series(context.comm, output_dir, "d_ale")
  {
    const MeshQuality at_rest = lifting.quality();
    reference_volume          = at_rest.volume;
    reference_cavity          = at_rest.cavity_volume;
    context.logger.info("ale: " + std::to_string(fluid_mesh.points.size()) + " vertices, " + p.choice.label() +
                        " lifting" + (p.choice.linear() ? " (CG + AMG)" : " (Newton, GMRES + AMG)") +
                        (p.choice.incremental ? ", incremental" : ", total"));
  }

  void LiftingDriver::run(Summary &summary, MechanicsLink *link)
  {
    const double dt = context.scene.time_step;
    const long   n  = context.scene.n_steps();
    long         step = context.restart_step ? read_checkpoint() + 1 : 1;
    if (!context.restart_step)
    {
      open_time_series(nullptr);
      write_fields(0, 0);
    }
    auto progress = context.make_progress(n, n * dt);
    try
    {
      for (; step <= n; ++step)
      {
        const double t = step * dt;
        coupling::set_current_step(step);
        if (link)
          link->receive_wall(step - 1); // d^n: explicit in the geometry, as the paper
        const auto start = std::chrono::steady_clock::now();
        lifting.begin_step(t);          // the wall displacement on the moving boundaries
        const NewtonRecord record  = solve_step(step, t);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const MeshQuality  quality = lifting.quality();
        if (quality.inverted > 0)
          throw RunError("ale: " + std::to_string(quality.inverted) + " inverted element(s) in time step " +
                         std::to_string(step) + " (t = " + std::to_string(t) + " s), one at " + quality.worst_place +
                         " (reference position); min det F " + std::to_string(quality.min_det_F));
        lifting.accept_step();
        if (link)
          link->send_lifting(step); // d_ALE^{n+1}
        write_row(t, record, quality, seconds);
        if (step % context.scene.output_every == 0)
          write_fields(t, unsigned(step / context.scene.output_every));
        // A written checkpoint is continued with a fresh preconditioner: so is this run.
        fresh_preconditioner = context.end_of_step(step, checkpoint(step), step == n);
        progress->update(step, t);
      }
    }
    catch (const RunError &)
    {
      // The last valid state stays readable: it is written, and the summary says how far the run got.
      lifting.restore_accepted();
      write_fields((step - 1) * dt, unsigned(n / context.scene.output_every + 1));
      summary.add("ale_failed_at_s", step * dt);
      summarise(summary, step - 1);
      if (context.logger.is_root())
        summary.merge_into(output_dir + "/summary.json");
      throw;
    }
    progress->finish("done");
    summarise(summary, n);
  }

  NewtonRecord LiftingDriver::solve_step(long step, double t)
  {
    double             reference = 0;
    const NewtonRecord record    = newton.solve(reference, [&](unsigned int it) {
      // A constant matrix keeps its AMG hierarchy for the whole run (from its first step, or
      // from a checkpoint, which a restarted run starts from).
      return it == 0 && (fresh_preconditioner || (p.rebuild_every_step && !lifting.constant_operator()));
    });
    fresh_preconditioner = false;
    counts.newton += record.iterations();
    for (const unsigned int k : record.linear_iterations)
      counts.krylov += k;
    if (!record.converged)
    {
      std::ostringstream why;
      why << "ale: Newton did not converge in time step " << step << " (t = " << t << " s): " << record.history();
      throw RunError(why.str());
    }
    return record;
  }

  std::unique_ptr<CheckpointWriter> LiftingDriver::checkpoint(long step)
  {
    Timers::Scope     scope(context.timers.section("checkpoint"));
    auto              state = std::make_unique<CheckpointWriter>(context.comm, checkpoint_folder(output_dir),
                                                                 context.participant, step, step * context.scene.time_step);
    CheckpointWriter &out   = *state;
    lifting.save(out);
    series.save(out);
    save_csv_size(out, "ale.csv", csv.get());
    counts.save(out, "ale counts", linear.n_preconditioner_setups());
    out.add_record("ale rows", rows);
    out.add("ale worst quality", {worst.min_det_F, worst.best_quality, worst.worst_quality, double(worst.inverted),
                                  worst.volume, worst.cavity_volume, worst_time});
    out.add_record("ale worst place", std::vector<char>(worst.worst_place.begin(), worst.worst_place.end()));
    return state;
  }

  long LiftingDriver::read_checkpoint()
  {
    const CheckpointReader in(context.comm, checkpoint_folder(output_dir), context.participant, *context.restart_step);
    lifting.restore(in);
    series.restore(in);
    open_time_series(&in);
    counts.restore(in, "ale counts");
    const std::vector<double> q = in.get("ale worst quality");
    rows              = in.get_records<StepRow>("ale rows");
    worst.min_det_F     = q.at(0);
    worst.best_quality  = q.at(1);
    worst.worst_quality = q.at(2);
    worst.inverted      = unsigned(q.at(3));
    worst.volume        = q.at(4);
    worst.cavity_volume = q.at(5);
    worst_time          = q.at(6);
    const std::vector<char> place = in.get_records<char>("ale worst place");
    worst.worst_place             = std::string(place.begin(), place.end());
    context.logger.info("continuing from " + in.file() + " (step " + std::to_string(in.step()) + ")");
    return long(in.step());
  }

  void LiftingDriver::open_time_series(const CheckpointReader *restart)
  {
    if (!context.logger.is_root())
      return;
    const std::vector<CsvWriter::Column> columns = {
      {"t", "s"},          {"min_det_F", ""},        {"best_quality", ""},        {"worst_quality", ""},
      {"inverted_elements", ""}, {"volume_change", ""}, {"ejection_fraction", ""}, {"newton_iterations", ""},
      {"krylov_iterations", ""}, {"step_seconds", "s"}};
    csv = open_csv(output_dir, "ale.csv", columns, restart);
  }

  void LiftingDriver::write_row(double t, const NewtonRecord &record, const MeshQuality &q, double seconds)
  {
    unsigned int krylov = 0;
    for (const unsigned int k : record.linear_iterations)
      krylov += k;
    if (q.worst_quality > worst.worst_quality || q.min_det_F < worst.min_det_F || worst.worst_quality == 0)
    {
      worst      = q;
      worst_time = t;
    }
    const double ejection = 1 - q.cavity_volume / reference_cavity;
    rows.push_back({t, ejection, q.worst_quality, q.min_det_F, record.iterations(), krylov, seconds});
    std::ostringstream line;
    line << "t = " << t << " s: ejection " << ejection << ", min det F " << q.min_det_F << ", quality " << q.best_quality << " .. " << q.worst_quality
         << " (worst at " << q.worst_place << "), " << record.iterations() << " Newton, " << krylov << " Krylov";
    context.logger.info(line.str());
    if (csv)
      csv->write_row({t, q.min_det_F, q.best_quality, q.worst_quality, double(q.inverted),
                      q.volume / reference_volume - 1, ejection, double(record.iterations()), double(krylov), seconds});
  }

  void LiftingDriver::write_fields(double t, unsigned int index)
  {
    series.add(t, lifting.write(series.directory(), "d_ale", index, t));
  }

  void LiftingDriver::summarise(Summary &summary, long steps) const
  {
    summary.add("ale_vertices", double(space.n_dofs() / 3));
    summary.add("ale_time_steps", double(steps));
    summary.add("ale_newton_iterations_per_step", steps > 0 ? double(counts.newton) / steps : 0.0);
    summary.add("ale_krylov_iterations_per_newton", counts.newton > 0 ? double(counts.krylov) / counts.newton : 0.0);
    summary.add("ale_preconditioner_setups", double(counts.setups(linear.n_preconditioner_setups())));
    summary.add("ale_min_det_F", worst.min_det_F);
    summary.add("ale_worst_quality", worst.worst_quality);
    summary.add("ale_worst_quality_time_s", worst_time);
    const MeshQuality now = lifting.quality();
    summary.add("ale_final_volume_change", now.volume / reference_volume - 1);
  }
} // namespace heart::ale
