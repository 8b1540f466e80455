#include "lifting_driver.h"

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
    open_time_series();
    write_fields(0, 0);
    auto progress = context.make_progress(n, n * dt);
    long step     = 1;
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
      // A constant matrix keeps its AMG hierarchy for the whole run.
      return it == 0 && (step == 1 || (p.rebuild_every_step && !lifting.constant_operator()));
    });
    newton_iterations += record.iterations();
    for (const unsigned int k : record.linear_iterations)
      krylov_iterations += k;
    if (!record.converged)
    {
      std::ostringstream why;
      why << "ale: Newton did not converge in time step " << step << " (t = " << t << " s): " << record.history();
      throw RunError(why.str());
    }
    return record;
  }

  void LiftingDriver::open_time_series()
  {
    if (!context.logger.is_root())
      return;
    csv = std::make_unique<CsvWriter>(output_dir + "/ale.csv",
                                      std::vector<CsvWriter::Column>{{"t", "s"},
                                                                     {"min_det_F", ""},
                                                                     {"best_quality", ""},
                                                                     {"worst_quality", ""},
                                                                     {"inverted_elements", ""},
                                                                     {"volume_change", ""},
                                                                     {"ejection_fraction", ""},
                                                                     {"newton_iterations", ""},
                                                                     {"krylov_iterations", ""},
                                                                     {"step_seconds", "s"}});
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
    summary.add("ale_newton_iterations_per_step", steps > 0 ? double(newton_iterations) / steps : 0.0);
    summary.add("ale_krylov_iterations_per_newton", newton_iterations > 0 ? double(krylov_iterations) / newton_iterations : 0.0);
    summary.add("ale_preconditioner_setups", double(linear.n_preconditioner_setups()));
    summary.add("ale_min_det_F", worst.min_det_F);
    summary.add("ale_worst_quality", worst.worst_quality);
    summary.add("ale_worst_quality_time_s", worst_time);
    const MeshQuality now = lifting.quality();
    summary.add("ale_final_volume_change", now.volume / reference_volume - 1);
  }
} // namespace heart::ale
