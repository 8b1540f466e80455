// A stand-in for mechanics_fsi_solver in the coupling with ale_solver: it sends a prescribed
// wall displacement d^n at the fluid mesh's Σ vertices (the Wall displacement function at
// t = n Δt), receives d_ALE^{n+1} at every fluid vertex, and checks that d_ALE equals the
// wall displacement it sent on Σ. It runs on one rank and uses coupling_lib and the program
// framework exactly as a solver.

#include "csv_writer.h"
#include "errors.h"
#include "fluid_domain.h"
#include "mesh_tags.h"
#include "program.h"
#include "scene.h"
#include "tet_mesh.h"

#include <deal.II/base/function_parser.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <set>

namespace
{
  using namespace heart;

  class FakeWall : public Program
  {
  public:
    std::string participant() const override { return "mechanics"; }
    std::string purpose() const override { return "protocol test participant: prescribed wall displacement for ale_solver"; }

    void declare_parameters(dealii::ParameterHandler &prm) const override
    {
      prm.declare_entry("Wall displacement", "0; 0; 0", dealii::Patterns::Anything(),
                        "d [m] on Sigma: three expressions of x, y, z [m] and t [s].");
    }
    void parse_parameters(dealii::ParameterHandler &prm, const SceneSettings &scene) override
    {
      expression = prm.get("Wall displacement");
      check_function(expression, 3, true, scene.file, "Mechanics/Wall displacement");
      folder = scene.case_folder;
    }

    void run(RunContext &context) override
    {
      const TetMesh          mesh = read_mesh(folder + "/fluid.msh", {});
      std::set<unsigned int> wall;
      for (std::size_t f = 0; f < mesh.faces.size(); ++f)
        if (mesh.face_ids[f] == tags::sigma)
          wall.insert(mesh.faces[f].begin(), mesh.faces[f].end());
      double shortest = std::numeric_limits<double>::max();
      for (const auto &cell : mesh.cells)
        for (unsigned int a = 0; a < 4; ++a)
          for (unsigned int b = a + 1; b < 4; ++b)
          {
            const auto &p = mesh.points[cell[a]], &q = mesh.points[cell[b]];
            shortest = std::min(shortest, std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
          }
      std::vector<coupling::Point> sigma, all;
      std::vector<long>            sigma_ids, all_ids;
      for (const unsigned int v : wall)
      {
        sigma.push_back({{mesh.points[v][0], mesh.points[v][1], mesh.points[v][2]}});
        sigma_ids.push_back(v);
      }
      for (std::size_t v = 0; v < mesh.points.size(); ++v)
      {
        all.push_back({{mesh.points[v][0], mesh.points[v][1], mesh.points[v][2]}});
        all_ids.push_back(long(v));
      }
      coupling::Coupling link(context.coupling_settings());
      link.add_mesh("sigma", sigma, std::vector<char>(sigma.size(), 1), sigma_ids, shortest);
      link.add_mesh("fluid", all, std::vector<char>(all.size(), 1), all_ids, shortest);
      for (const auto &c : coupling::fluid_domain_channels())
        link.add_channel(c);
      link.initialize();

      dealii::FunctionParser<3> f(3);
      f.initialize("x,y,z,t", expression, {}, true);
      const auto wall_at = [&](double t) {
        f.set_time(t);
        std::vector<double> d;
        for (const unsigned int v : wall)
          for (unsigned int c = 0; c < 3; ++c)
            d.push_back(f.value(dealii::Point<3>(mesh.points[v][0], mesh.points[v][1], mesh.points[v][2]), c));
        return d;
      };
      std::unique_ptr<CsvWriter> csv;
      if (context.logger.is_root())
        csv = std::make_unique<CsvWriter>(context.output_dir + "/fake_wall.csv",
                                          std::vector<CsvWriter::Column>{{"t", "s"}, {"max_d_ALE", "m"}, {"wall_mismatch", "m"}});
      const double dt = context.scene.time_step;
      link.send("d_Sigma", 0, 0, wall_at(0));
      std::vector<double> sent = wall_at(0), d_ale;
      for (long step = 1; step <= context.scene.n_steps(); ++step)
      {
        coupling::set_current_step(step);
        link.receive("d_ALE", step, 0, d_ale);
        // d_ALE^{n+1} lifts d^n: on Σ it is what was sent before this step.
        double mismatch = 0, largest = 0;
        std::size_t k = 0;
        for (const unsigned int v : wall)
        {
          for (unsigned int c = 0; c < 3; ++c)
            mismatch = std::max(mismatch, std::abs(d_ale[3 * v + c] - sent[3 * k + c]));
          ++k;
        }
        for (const double value : d_ale)
          largest = std::max(largest, std::abs(value));
        if (mismatch > 1e-12)
          throw RunError("step " + std::to_string(step) + ": d_ALE differs from the wall displacement on Sigma by " +
                         std::to_string(mismatch) + " m");
        if (csv)
          csv->write_row({step * dt, largest, mismatch});
        if (step < context.scene.n_steps())
        {
          sent = wall_at(step * dt);
          link.send("d_Sigma", step, 0, sent);
        }
      }
      context.report_replay(link.finish());
    }

  private:
    std::string expression = "0; 0; 0", folder;
  };
} // namespace

int main(int argc, char **argv)
{
  FakeWall program;
  return heart::run_program(argc, argv, program);
}
