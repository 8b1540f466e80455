// The valves follow the fluid domain (reference paper appendix D: Γ = Γ^closed + c d_k +
// d_ALE(Γ^closed)). The fluid block interpolates ale_solver's d_ALE, given at its cells'
// vertices, at the valve's vertices in the reference domain (FluidDynamics::mesh_displacement_at),
// and the valve moves there (RiisValve::move), as RiisValves::step does in every step. A P1
// field reproduces an affine displacement exactly, so every valve vertex must move by exactly
// that displacement: inside cells, on cell faces, on the partition's boundary (run on one rank
// and on two), and on a rim just outside the discrete wall, where it is extrapolated from the
// nearest cell.

#include "fluid_dynamics.h"
#include "riis_valve.h"
#include "simplex_space.h"
#include "timers.h"

#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/tria.h>

#include <gtest/gtest.h>

#include <mpi.h>

using namespace heart;
using namespace heart::mechanics;

namespace
{
  /// d_ALE(X) = A X + b [m]: a stretch, a shear and a shift of the order of a heartbeat's.
  Point3 affine(const Point3 &X)
  {
    return {{0.05 * X[0] + 0.02 * X[2] + 1e-3, -0.03 * X[1] + 0.01 * X[0] - 2e-3, 0.08 * X[2] + 5e-4}};
  }

  /// A valve across the box at z = 21 mm: a fan of triangles around its centre whose rim
  /// reaches 0.4 mm beyond the walls x = 0 and x = 20 mm; the open configuration is the fan
  /// folded towards +z.
  CaseValve crossing_valve()
  {
    CaseValve valve;
    valve.name = "AV";
    const Point3 centre{{0.01, 0.01, 0.021}};
    valve.closed.vertices = {centre};
    valve.opening         = {{{0, 0, 0}}};
    const unsigned int n  = 12;
    for (unsigned int k = 0; k < n; ++k)
    {
      const double a = 2 * M_PI * k / n, r = 0.0104;
      valve.closed.vertices.push_back({{centre[0] + r * std::cos(a), centre[1] + 0.6 * r * std::sin(a), centre[2]}});
      valve.opening.push_back({{-0.3 * r * std::cos(a), -0.3 * r * std::sin(a), 0.008}});
      valve.closed.triangles.push_back({{0, 1 + k, 1 + (k + 1) % n}});
    }
    return valve;
  }
} // namespace

TEST(ValveMotion, AValveFollowsAnAffineFluidDomainMotionExactlyOnAnyPartition)
{
  dealii::Triangulation<3> serial;
  dealii::GridGenerator::subdivided_hyper_rectangle_with_simplices(serial, {4, 4, 6}, dealii::Point<3>(0, 0, 0),
                                                                    dealii::Point<3>(0.02, 0.02, 0.04));
  DistributedMesh mesh(MPI_COMM_WORLD, serial);
  SimplexSpace    space(mesh, 1, 4);
  Timers          timers;
  FluidParameters parameters;
  parameters.walls = {0}; // the box's one boundary id
  FluidDynamics fluid(space, parameters, timers);
  std::vector<dealii::Tensor<1, 3>> at_vertices;
  for (const auto &cell : fluid.local_cells())
    for (unsigned int v = 0; v < 4; ++v)
    {
      const Point3 d = affine({{cell->vertex(v)[0], cell->vertex(v)[1], cell->vertex(v)[2]}});
      at_vertices.emplace_back(dealii::Tensor<1, 3>({d[0], d[1], d[2]}));
    }
  fluid.set_mesh_displacement(at_vertices);
  ASSERT_TRUE(fluid.moving_mesh());

  const CaseValve valve = crossing_valve();
  RiisValve       surface(valve, RiisValve::Parameters());
  const double    c = 0.3;
  for (int repeat = 0; repeat < 2; ++repeat) // the second with the kept location of the points
  {
    surface.move(c, fluid.mesh_displacement_at(surface.closed_vertices()));
    const auto &now = surface.current_vertices();
    ASSERT_EQ(now.size(), valve.closed.vertices.size());
    for (std::size_t i = 0; i < now.size(); ++i)
    {
      const Point3 d = affine(valve.closed.vertices[i]);
      for (unsigned int k = 0; k < 3; ++k)
        EXPECT_NEAR(now[i][k], valve.closed.vertices[i][k] + c * valve.opening[i][k] + d[k], 1e-15)
          << "vertex " << i << ", component " << k;
    }
  }
}
