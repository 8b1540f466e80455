#include "lifting_study.h"

#include "errors.h"
#include "lifting_driver.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <sstream>

namespace heart::ale
{
  LiftingStudy::LiftingStudy(RunContext &context, const AleParameters &parameters, TetMesh fluid_mesh)
    : context(context)
    , p(parameters)
    , mesh(std::move(fluid_mesh))
  {}

  void LiftingStudy::run(Summary &summary)
  {
    std::vector<Result> results;
    for (std::size_t k = 0; k < p.compare.size(); ++k)
    {
      context.logger.info("ale stress test, lifting " + std::to_string(k + 1) + " of " + std::to_string(p.compare.size()) +
                          ": " + p.compare[k].label());
      results.push_back(run_one(p.compare[k]));
    }
    summary.add("ale_vertices", double(mesh.points.size()));
    report(results, summary);
  }

  LiftingStudy::Result LiftingStudy::run_one(const LiftingChoice &choice)
  {
    AleParameters q = p;
    q.choice        = choice;
    const std::string dir = context.output_dir + "/" + choice.folder();
    if (context.logger.is_root())
      std::filesystem::create_directories(dir);
    MPI_Barrier(context.comm);
    Result result;
    result.choice = choice;
    std::unique_ptr<LiftingDriver> driver;
    {
      Timers::Scope scope(context.timers.section("ale set-up (mesh, DoFs, matrix pattern)"));
      driver = std::make_unique<LiftingDriver>(context, q, mesh, dir);
    }
    try
    {
      Summary own;
      driver->run(own);
      result.survived = true;
    }
    catch (const RunError &e)
    {
      // The failure is the stress test's answer for this lifting, not the end of the run.
      result.failure = e.what();
      context.logger.info(choice.label() + " fails: " + result.failure);
    }
    const auto  &rows = driver->history();
    const double nan  = std::numeric_limits<double>::quiet_NaN();
    result.quality_at = result.min_det_F_at = result.ejection_at = nan;
    unsigned long newton = 0, krylov = 0;
    double        seconds = 0, steps = 0;
    for (const auto &row : rows)
    {
      result.largest_ejection = std::max(result.largest_ejection, row.ejection_fraction);
      if (std::isnan(result.ejection_at) && row.ejection_fraction >= p.compare_at_ejection)
        result.quality_at = row.worst_quality, result.min_det_F_at = row.min_det_F, result.ejection_at = row.ejection_fraction;
      if (!std::isnan(result.ejection_at))
        continue;
      newton += row.newton;
      krylov += row.krylov;
      seconds += row.seconds;
      ++steps;
    }
    steps                  = std::max(steps, 1.0);
    result.newton_per_step = newton / steps;
    result.krylov_per_step = krylov / steps;
    result.ms_per_step     = 1e3 * seconds / steps;
    return result;
  }

  void LiftingStudy::report(const std::vector<Result> &results, Summary &summary) const
  {
    std::ostringstream table, csv;
    const double       at = p.compare_at_ejection;
    table << std::fixed << std::setprecision(3) << "ale stress test (ejection fraction of the cavity, worst quality q and min det F at EF "
          << at << "; iterations and time per step below it):\n"
          << std::left << std::setw(34) << "  lifting" << std::right << std::setw(12) << "largest EF" << std::setw(10) << "to end"
          << std::setw(10) << "q" << std::setw(10) << "min detF" << std::setw(9) << "Newton" << std::setw(9) << "Krylov"
          << std::setw(11) << "ms/step" << "\n";
    csv << "lifting,largest_ejection_fraction,survived,ejection_fraction_compared,worst_quality_at,min_det_F_at,"
           "newton_per_step,krylov_per_step,ms_per_step\n";
    for (const Result &r : results)
    {
      table << "  " << std::left << std::setw(32) << r.choice.label() << std::right << std::setw(12) << r.largest_ejection
            << std::setw(10) << (r.survived ? "yes" : "no") << std::setw(10) << r.quality_at << std::setw(10) << r.min_det_F_at
            << std::setw(9) << std::setprecision(2) << r.newton_per_step << std::setw(9) << r.krylov_per_step << std::setw(11)
            << r.ms_per_step << std::setprecision(3) << "\n";
      csv << std::setprecision(8) << r.choice.label() << "," << r.largest_ejection << "," << int(r.survived) << ","
          << r.ejection_at << "," << r.quality_at << "," << r.min_det_F_at << "," << r.newton_per_step << ","
          << r.krylov_per_step << "," << r.ms_per_step << "\n";
      const std::string key = "ale_stress_" + r.choice.folder();
      summary.add(key + "_largest_ejection_fraction", r.largest_ejection);
      summary.add(key + "_worst_quality_at_ejection", r.quality_at);
    }
    context.logger.info(table.str());
    summary.add("ale_stress_compared_at_ejection_fraction", at);
    if (!context.logger.is_root())
      return;
    std::ofstream(context.output_dir + "/liftings.csv") << csv.str();
    std::ofstream(context.output_dir + "/liftings.txt") << table.str();
  }
} // namespace heart::ale
