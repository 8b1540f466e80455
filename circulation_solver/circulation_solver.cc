// circulation_solver: the closed-loop 0D circulation (reference paper, appendix B), on its
// own with all four chambers as time-varying elastances, or coupled to a 3D left heart.

#include "beat_analysis.h"
#include "closed_loop_circulation.h"
#include "checkpoint.h"
#include "csv_writer.h"
#include "cavity_coupling.h"
#include "errors.h"
#include "fluid_coupling.h"
#include "program.h"
#include "runge_kutta4.h"
#include "summary.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <memory>
#include <sstream>
#include <vector>

namespace heart::circulation
{
  class CirculationSolver : public Program
  {
  public:
    std::string participant() const override { return "circulation"; }
    std::string purpose() const override
    {
      return "closed-loop lumped-parameter circulation (four elastance chambers, four "
             "valves, systemic and pulmonary RLC compartments), explicit RK4";
    }

    void declare_parameters(dealii::ParameterHandler &prm) const override
    {
      CirculationParameters::declare(prm);
      prm.declare_entry("Limit cycle tolerance", "1e-3", dealii::Patterns::Double(1e-14, 1),
                        "With Time/Run until limit cycle: the limit cycle is reached when the "
                        "largest beat-to-beat relative change of EDV, ESV, max p_LV, mean aortic "
                        "pressure and RV EDV/ESV is below this.");
      prm.declare_entry("Left heart", "elastance",
                        dealii::Patterns::Selection("elastance|fluid|cavity"),
                        "elastance: LA, LV, mitral and aortic valves in this model. fluid: they "
                        "are the 3D fluid of mechanics_fsi_solver; this model receives Q_PV and "
                        "Q_AV and sends p_in and p_out (reference paper sec. 2.8). cavity: the "
                        "LV is a 3D cavity of mechanics_fsi_solver, iterated implicitly inside "
                        "each step (needs Coupling/Implicit pairs = circulation:mechanics).");
    }

    void parse_parameters(dealii::ParameterHandler &prm, const SceneSettings &scene) override
    {
      parameters = CirculationParameters::parse(prm, scene.file);
      tolerance         = prm.get_double("Limit cycle tolerance");
      left_heart         = prm.get("Left heart");
      if (left_heart == "fluid" && scene.until_limit_cycle)
        throw InputError(scene.file, "Time/Run until limit cycle", "true",
                         "the fluid programs do not take part in the limit-cycle stop yet (Left heart = "
                         "fluid); the cavity coupling and the 0D model alone do");
      if (left_heart == "elastance" && scene.participants.size() > 1)
        throw InputError(scene.file, "Circulation/Left heart", "elastance",
                         "the scene has other participants; with a 0D left heart nothing would "
                         "be coupled (use fluid or cavity)");
      const double duration =
        scene.end_time > 0 ? scene.end_time : scene.n_beats * scene.heartbeat_period();
      // A coupled run may be shorter (a verification of the coupling): it then has no indicators.
      if (left_heart == "elastance" && duration < scene.heartbeat_period() * (1 - 1e-9))
        throw InputError(scene.file, "Time/End time", std::to_string(scene.end_time),
                         "the circulation needs at least one heartbeat (" +
                           std::to_string(scene.heartbeat_period()) + " s) for its indicators");
      if (left_heart != "elastance" && !scene.names_participant("mechanics"))
        throw InputError(scene.file, "Circulation/Left heart", left_heart,
                         "needs the participant 'mechanics' in Scene/Participants");
      if (left_heart != "fluid" && !(parameters.VEN_PUL.L > 0))
        throw InputError(scene.file, "Circulation/Pulmonary veins/L", std::to_string(parameters.VEN_PUL.L),
                         "inductance must be positive unless Left heart = fluid (its flow is then the 3D model's)");
      if (left_heart == "cavity" && !scene.implicit("circulation", "mechanics"))
        throw InputError(scene.file, "Coupling/Implicit pairs", "",
                         "Left heart = cavity needs the pair circulation:mechanics");

      // The explicit scheme must resolve the fastest activation ramp.
      const double T_C = parameters.shortest_contraction(scene.heartbeat_period());
      if (scene.time_step > 0.1 * T_C)
        throw InputError(scene.file, "Time/Time step", std::to_string(scene.time_step),
                         "larger than a tenth of the shortest contraction time T_C = " +
                           std::to_string(T_C) + " s");
    }

    void run(RunContext &context) override;
    /// Every mode continues from a checkpoint (coupled to the fluid the exchange is explicit:
    /// the 0D state is all there is).
    bool supports_restart() const override { return true; }

  private:
    /// The CSV files, new or continued from the byte sizes of a checkpoint.
    void open_outputs(const RunContext &context, const std::vector<double> &continue_at);
    /// Everything a continued run needs after `step` (docs/reliability.md).
    /// The state at the end of `step`, for RunContext::end_of_step.
    std::unique_ptr<CheckpointWriter> checkpoint(unsigned long step, const State &c, const RunContext &context) const;
    /// Restores c and the analysis from the restart checkpoint; returns its CSV sizes.
    std::vector<double> read_checkpoint(State &c, const RunContext &context);
    void set_up_coupling(const RunContext &context);
    /// The paper's Table 2 as text: this beat's indicators, the normal ranges, the paper's values.
    /// Reference paper, sec. 3.1, step 4, for this left heart: advances c from t to t + dt.
    void advance(long step, double t, double dt, State &c, Timers &timers);
    void finish_coupling(const RunContext &context);
    void check_physical(unsigned long step, double t, const State &c) const;
    /// Analysis and output of the state at step `step`; true once the limit cycle is reached.
    bool record(unsigned long step, double t, const State &c, const RunContext &context);
    /// Logs and writes a finished beat; true when it ends the run (limit cycle reached).
    bool close_beat(const BeatIndicators &beat, const RunContext &context);
    void finish(const RunContext &context, double t);
    void write_summary(const RunContext &context, long steps) const;

    CirculationParameters                  parameters;
    std::string                            left_heart         = "elastance";
    std::unique_ptr<FluidCoupling>         fluid;
    std::unique_ptr<CavityCoupling>        cavity;
    double                                 cavity_pressure  = 0;
    unsigned long                          cavity_iterations = 0;
    double                                 tolerance         = 1e-3;
    std::unique_ptr<ClosedLoopCirculation> model;
    std::unique_ptr<BeatAnalysis>          analysis;
    std::vector<BeatIndicators>            beats_done;
    std::unique_ptr<CsvWriter>             series, beats;
    double                                 blood_min = 0, blood_max = 0, compute_time = 0;
  };

  void CirculationSolver::open_outputs(const RunContext &context, const std::vector<double> &continue_at)
  {
    const auto open = [&](const std::string &name, const std::vector<CsvWriter::Column> &columns, std::size_t k) {
      const std::string path = context.output_dir + "/" + name;
      return continue_at.empty() ? std::make_unique<CsvWriter>(path, columns)
                                 : std::make_unique<CsvWriter>(path, columns, std::uint64_t(continue_at.at(k)));
    };
    std::vector<CsvWriter::Column> columns = {{"t", "s"}, {"beat", ""}};
    for (unsigned int i = 0; i < n_states; ++i)
      columns.push_back({ClosedLoopCirculation::state_names()[i],
                         ClosedLoopCirculation::state_units()[i]});
    for (const char *p : {"p_LA", "p_LV", "p_RA", "p_RV"})
      columns.push_back({p, "mmHg"});
    for (const char *q : {"Q_MV", "Q_AV", "Q_TV", "Q_PV"})
      columns.push_back({q, "mL/s"});
    columns.push_back({"p_AO", "mmHg"});
    columns.push_back({"V_total", "mL"});
    series = open("circulation.csv", columns, 0);

    std::vector<CsvWriter::Column> beat_columns;
    for (const auto &[name, unit] : BeatIndicators::columns())
      beat_columns.push_back({name, unit});
    beats = open("beats.csv", beat_columns, 1);
  }

  void CirculationSolver::run(RunContext &context)
  {
    const double        period  = context.scene.heartbeat_period();
    const double        dt      = context.scene.time_step;
    const unsigned long n_steps = context.scene.n_steps();
    // The couplings hold MPI and HDF5 state: they go when run() ends, also by an exception,
    // and so before MPI_Finalize.
    struct Release
    {
      CirculationSolver &solver;
      ~Release()
      {
        solver.fluid.reset();
        solver.cavity.reset();
      }
    } release{*this};

    Timers::Section &integration = context.timers.section("time integration (RK4)");
    Timers::Section &recording   = context.timers.section("analysis and output");
    std::unique_ptr<ProgressReporter> progress;
    {
      Timers::Scope setup(context.timers.section("setup"));
      using LeftHeart = ClosedLoopCirculation::LeftHeart;
      model           = std::make_unique<ClosedLoopCirculation>(
        parameters, period,
        left_heart == "fluid" ? LeftHeart::external
                              : (left_heart == "cavity" ? LeftHeart::cavity : LeftHeart::elastance));
      analysis = std::make_unique<BeatAnalysis>(period, dt, left_heart != "fluid");
      set_up_coupling(context);
      progress = context.make_progress(n_steps, n_steps * dt);
    }
    State c = model->initial_state();
    if (cavity && !context.restart_step)
      {
        // The 3D cavity after the mechanics ramp sets the 0D LV volume (and the blood volume).
        const double V0 = cavity->initial_volume();
        context.logger.info("LV volume at t = 0 from mechanics: " + std::to_string(V0) + " mL (the preset's " +
                            std::to_string(c[V_LV]) + " mL)");
        c[V_LV]         = V0;
        cavity_pressure = ElastanceChamber(parameters.LV, period).pressure(0.0, V0);
        model->set_cavity_pressure(cavity_pressure);
      }
    blood_min = blood_max = model->total_blood_volume(c);
    const std::vector<double> continue_at = context.restart_step ? read_checkpoint(c, context) : std::vector<double>();
    if (context.logger.is_root())
      open_outputs(context, continue_at);

    const unsigned long first = context.restart_step ? *context.restart_step + 1 : 0;
    double              t     = context.restart_step ? *context.restart_step * dt : 0;
    for (unsigned long step = first; step <= n_steps; ++step)
      {
        coupling::set_current_step(long(step));
        if (step > 0)
          {
            advance(long(step), t, dt, c, context.timers);
            t = step * dt;
          }
        check_physical(step, t, c);
        bool limit_cycle;
        {
          Timers::Scope scope(recording);
          limit_cycle = record(step, t, c, context);
        }
        // Coupled, it stops only where every partner decides with it.
        if (cavity && context.scene.until_limit_cycle)
          limit_cycle = context.scene.limit_cycle_decision_at(long(step)) && cavity->stop_together(long(step), limit_cycle);
        context.end_of_step(step, checkpoint(step, c, context), step == n_steps || limit_cycle);
        progress->update(step, t);
        if (limit_cycle)
          break;
      }
    compute_time = integration.seconds;
    finish_coupling(context);
    finish(context, t);
    progress->finish("done");
  }

  std::unique_ptr<CheckpointWriter> CirculationSolver::checkpoint(unsigned long step, const State &c,
                                                                 const RunContext &context) const
  {
    Timers::Scope     scope(context.timers.section("checkpoint"));
    auto              state = context.checkpoint_writer(step);
    CheckpointWriter &out   = *state;
    out.add("state", std::vector<double>(c.begin(), c.end()));
    out.add("time step and period", {context.scene.time_step, context.scene.heartbeat_period()});
    out.add("blood volume range", {blood_min, blood_max});
    out.add("csv bytes", series ? std::vector<double>{double(series->size()), double(beats->size())}
                                : std::vector<double>{0, 0});
    out.add_record("beat analysis", std::vector<BeatAnalysis>{*analysis});
    out.add_record("beats", beats_done);
    if (cavity)
      {
        out.add("cavity pressure and iterations", {cavity_pressure, double(cavity_iterations)});
        out.add("cavity acceleration history", cavity->history());
      }
    return state;
  }

  std::vector<double> CirculationSolver::read_checkpoint(State &c, const RunContext &context)
  {
    const CheckpointReader in(context.comm, checkpoint_folder(context.output_dir), context.participant,
                              *context.restart_step);
    const std::vector<double> state = in.get("state"), clock = in.get("time step and period"),
                              range = in.get("blood volume range");
    if (state.size() != c.size())
      throw RunError(in.file() + ": " + std::to_string(state.size()) + " states, this model has " +
                     std::to_string(c.size()));
    if (clock.at(0) != context.scene.time_step)
      throw InputError(context.scene.file, "Time/Time step", std::to_string(context.scene.time_step),
                       "the checkpoint " + in.file() + " was written with " + std::to_string(clock.at(0)) + " s");
    if (clock.at(1) != context.scene.heartbeat_period())
      throw InputError(context.scene.file, "Time/Heart rate", std::to_string(context.scene.heart_rate),
                       "the checkpoint " + in.file() + " was written with a period of " + std::to_string(clock.at(1)) + " s");
    std::copy(state.begin(), state.end(), c.begin());
    blood_min = range.at(0);
    blood_max = range.at(1);
    in.get_record("beat analysis", *analysis);
    beats_done = in.get_records<BeatIndicators>("beats");
    if (cavity)
      {
        const std::vector<double> pressure = in.get("cavity pressure and iterations");
        cavity_pressure                    = pressure.at(0);
        cavity_iterations                  = (unsigned long)pressure.at(1);
        model->set_cavity_pressure(cavity_pressure);
        cavity->restore_history(in.get("cavity acceleration history"));
      }
    context.logger.info("continuing from " + in.file() + " (step " + std::to_string(in.step()) + ", t = " +
                        std::to_string(in.time()) + " s, " + std::to_string(beats_done.size()) + " beats done)");
    return in.get("csv bytes");
  }

  void CirculationSolver::set_up_coupling(const RunContext &context)
  {
    if (left_heart == "fluid")
      fluid = std::make_unique<FluidCoupling>(context);
    if (left_heart == "cavity")
      cavity = std::make_unique<CavityCoupling>(context);
  }

  void CirculationSolver::advance(long step, double t, double dt, State &c, Timers &timers)
  {
    Timers::Section &integration = timers.section("time integration (RK4)");
    const auto rhs = [this](double s, const State &y, State &dydt) { model->rhs(s, y, dydt); };
    if (cavity)
      {
        // Iterate the cavity pressure; every iteration restarts the RK4 step from c^n.
        Timers::Scope scope(timers.section("cavity iterations (exchange and RK4)"));
        const State   start = c;
        cavity_iterations += cavity->iterate(step, cavity_pressure, [&](double p) {
          Timers::Scope inner(integration);
          c = start;
          model->set_cavity_pressure(p);
          runge_kutta4_step(rhs, t, dt, c);
          return c[V_LV];
        });
        return;
      }
    // With a 3D fluid: flows in, an explicit RK4 step, pressures out.
    Timers::Section &exchange = timers.section("coupling exchange");
    if (fluid)
      {
        Timers::Scope scope(exchange);
        const auto [Q_PV, Q_AV] = fluid->receive_flows(step);
        model->set_left_heart_flows(c, Q_PV, Q_AV);
      }
    {
      Timers::Scope scope(integration);
      runge_kutta4_step(rhs, t, dt, c);
    }
    if (fluid)
      {
        Timers::Scope scope(exchange);
        // With their derivatives by the sections' outward flux (-Q_PV at the veins, Q_AV at the
        // aorta), so that the fluid takes R and L implicitly (coupling_lib/left_heart_flow.h).
        fluid->send_pressures(step, {model->pulmonary_outlet_pressure(c), model->pulmonary_vein_impedance(dt)},
                              {model->evaluate(t + dt, c).p_AO, parameters.R_upstream_SYS});
      }
  }

  void CirculationSolver::finish_coupling(const RunContext &context)
  {
    std::vector<coupling::ReplayDifference> report;
    if (fluid)
      report = fluid->finish();
    if (cavity)
      {
        report = cavity->finish();
        context.logger.info("cavity coupling: " + std::to_string(cavity_iterations) +
                            " iterations in all");
      }
    context.report_replay(report);
  }

  void CirculationSolver::check_physical(unsigned long step, double t, const State &c) const
  {
    const auto &names = ClosedLoopCirculation::state_names();
    for (unsigned int i = 0; i < n_states; ++i)
      // An unstable explicit step shows first as an oscillation that empties a chamber: a
      // negative volume, long before the states overflow.
      if (!std::isfinite(c[i]) || (names[i].rfind("V_", 0) == 0 && c[i] < 0))
        throw RunError("step " + std::to_string(step) + ", t = " + std::to_string(t) + " s: " + names[i] + " = " +
                       std::to_string(c[i]) + (std::isfinite(c[i]) ? " mL, below zero" : ", not finite") +
                       " (time step too large for the explicit scheme?)");
  }

  bool CirculationSolver::record(unsigned long step, double t, const State &c,
                                 const RunContext &context)
  {
    const Algebraic a            = model->evaluate(t, c);
    const double    blood_volume = model->total_blood_volume(c);
    blood_min = std::min(blood_min, blood_volume);
    blood_max = std::max(blood_max, blood_volume);
    if (series && step % context.scene.output_every == 0)
      {
        std::vector<double> row = {t, double(beats_done.size() + 1)};
        row.insert(row.end(), c.begin(), c.end());
        row.insert(row.end(), {a.p_LA, a.p_LV, a.p_RA, a.p_RV, a.Q_MV, a.Q_AV, a.Q_TV, a.Q_PV,
                               a.p_AO, blood_volume});
        series->write_row(row);
      }
    const auto finished =
      analysis->add_sample({t, c[V_LV], c[V_RV], a.p_LV, a.p_AO, a.Q_AV, a.Q_MV > 0, a.Q_AV > 0, blood_volume});
    return finished && close_beat(*finished, context);
  }

  bool CirculationSolver::close_beat(const BeatIndicators &beat, const RunContext &context)
  {
    beats_done.push_back(beat);
    if (beats)
      beats->write_row(beat.values());
    std::ostringstream line;
    line << "beat " << beat.beat << ": EDV " << beat.EDV << " mL, ESV " << beat.ESV << " mL, EF "
         << beat.EF << " %, max p_LV " << beat.p_LV_max << " mmHg, aortic " << beat.p_AO_min
         << "/" << beat.p_AO_max << " mmHg";
    if (beats_done.size() < 2)
      {
        context.logger.info(line.str());
        return false;
      }
    const double change = beat.relative_change(beats_done[beats_done.size() - 2]);
    line << ", beat-to-beat change " << change;
    context.logger.info(line.str());
    return context.scene.until_limit_cycle && change < tolerance;
  }

  void CirculationSolver::finish(const RunContext &context, double t)
  {
    if (series)
      {
        series->flush();
        beats->flush();
      }
    if (beats_done.empty() && left_heart == "elastance")
      throw RunError("the run is shorter than one heartbeat: no indicators");
    const bool limit_cycle =
      beats_done.size() >= 2 &&
      beats_done.back().relative_change(beats_done[beats_done.size() - 2]) < tolerance;
    if (context.scene.until_limit_cycle && !limit_cycle)
      throw RunError("no limit cycle within " + std::to_string(context.scene.n_beats) +
                     " beats (Time/Number of beats); Circulation/Limit cycle tolerance " +
                     std::to_string(tolerance));
    context.logger.info("time integration of " + std::to_string(beats_done.size()) +
                        " beats (" + std::to_string(std::lround(t / context.scene.time_step)) +
                        " RK4 steps): " + std::to_string(compute_time) + " s");
    if (context.logger.is_root())
      write_summary(context, std::lround(t / context.scene.time_step));
    if (context.scene.until_limit_cycle)
      context.logger.info("limit cycle reached at beat " + std::to_string(beats_done.size()) +
                          " (Circulation/Limit cycle tolerance " + std::to_string(tolerance) + ")");
  }

  void CirculationSolver::write_summary(const RunContext &context, long steps) const
  {
    Summary s;
    s.add("scene", context.scene.name);
    s.add("circulation_beats", double(beats_done.size()));
    s.add("heart_rate_bpm", context.scene.heart_rate);
    s.add("time_step_s", context.scene.time_step);
    if (left_heart == "cavity")
      s.add("cavity_iterations_per_step", steps > 0 ? double(cavity_iterations) / steps : 0.0);
    s.add("circulation_compute_time_s", compute_time);
    if (beats_done.empty())
      {
        context.logger.info("no complete heartbeat: no beat indicators in the summary");
        // With the 3D left heart the 0D part's volume changes by what the 3D domain holds:
        // mechanics_fsi_solver's post-processing reports the total (blood_volume.csv).
        if (left_heart != "fluid")
          s.add("blood_volume_drift_run_relative", (blood_max - blood_min) / blood_max);
        s.merge_into(context.summary_file());
        return;
      }
    const BeatIndicators &last = beats_done.back();
    s.add("RV_EDV_mL", last.RV_EDV);
    s.add("RV_ESV_mL", last.RV_ESV);
    // With the 3D left heart its LV, aortic valve and aorta are mechanics_fsi_solver's: it
    // writes their indicators.
    if (left_heart == "fluid")
      {
        s.add("blood_volume_0D_part_mL", last.blood_volume);
        s.merge_into(context.summary_file());
        return;
      }
    last.add_to(s);
    s.add("blood_volume_mL", last.blood_volume);
    s.add("blood_volume_drift_last_beat_relative", last.blood_volume_drift);
    s.add("blood_volume_drift_run_relative", (blood_max - blood_min) / blood_max);
    s.merge_into(context.summary_file());
    write_indicator_table(context.output_dir + "/indicators.txt", last, beats_done.size());
  }

} // namespace heart::circulation

int main(int argc, char **argv)
{
  heart::circulation::CirculationSolver solver;
  return heart::run_program(argc, argv, solver);
}
