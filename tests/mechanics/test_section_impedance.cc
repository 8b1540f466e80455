// A 0D model's pressure on fluid sections, implicit in the step (FluidDynamics::
// set_section_pressure with an impedance; the pulmonary veins' p = p_VEN - R Q - L dQ/dt of the
// reference paper's app. B): the residual takes p = p0 + Z (F - F0) at the iterate's flux F,
// and the Jacobian with its rank-one term Z b bᵀ (LowRankOperator) is the residual's exact
// derivative. What the term adds to the residual is linear in u, so its part of a finite
// difference must match the Jacobian's term to round-off (the element's own Jacobian misses its
// residual by 2e-6 here, with and without the term); without the term it misses by Z (bᵀδ) b.
// On one rank and on two.

#include "cell_matrix.h"
#include "fluid_dynamics.h"
#include "low_rank_operator.h"
#include "simplex_space.h"
#include "timers.h"

#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/tria.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace heart;
using namespace heart::mechanics;

namespace
{
  /// A 1 x 1 x 3 cm channel: side walls (ids 0-3), a vein-like inlet section at z = 0 (id 4) and
  /// an outlet at z = 3 cm (id 5), both with 0D pressures.
  struct Channel
  {
    Channel()
    {
      dealii::GridGenerator::subdivided_hyper_rectangle_with_simplices(serial, {2, 2, 5}, dealii::Point<3>(0, 0, 0),
                                                                        dealii::Point<3>(0.01, 0.01, 0.03));
      // deal.II 9.4 does not colorize simplex boxes: the ids by the faces' centres.
      for (const auto &cell : serial.active_cell_iterators())
        for (const auto &face : cell->face_iterators())
          if (face->at_boundary())
          {
            const dealii::Point<3> x = face->center();
            face->set_boundary_id(x[2] < 1e-9 ? 4 : x[2] > 0.03 - 1e-9 ? 5 : x[0] < 1e-9 ? 0 : x[0] > 0.01 - 1e-9 ? 1 : x[1] < 1e-9 ? 2 : 3);
          }
      mesh  = std::make_unique<DistributedMesh>(MPI_COMM_WORLD, serial);
      space = std::make_unique<SimplexSpace>(*mesh, 1, 4);
      parameters.walls                  = {0, 1, 2, 3};
      parameters.pressure_boundaries    = {{4, "p_in"}, {5, "p_out"}};
      parameters.circulation_sections   = {{4, true}, {5, false}};
      parameters.element.dt             = 2e-4;
      fluid = std::make_unique<FluidDynamics>(*space, parameters, timers);
      fluid->begin_step(parameters.element.dt);
    }

    /// A velocity with flux through both sections, away from the walls' Dirichlet DoFs.
    std::vector<double> field(double scale) const
    {
      std::vector<double> values;
      for (const auto dof : owned_free())
        values.push_back(scale * (0.1 + 0.05 * std::sin(1.7 * double(dof))));
      return values;
    }
    std::vector<PetscInt> owned_free() const
    {
      std::vector<PetscInt> free;
      const auto           &fixed = fluid->dirichlet_dofs();
      for (const auto dof : space->owned())
        if (std::find(fixed.begin(), fixed.end(), PetscInt(dof)) == fixed.end())
          free.push_back(PetscInt(dof));
      return free;
    }
    dealii::PETScWrappers::MPI::Vector residual_at(const std::vector<double> &u, CellMatrix *jacobian = nullptr)
    {
      fluid->impose(owned_free(), u);
      dealii::PETScWrappers::MPI::Vector r = space->owned_vector();
      fluid->assemble(r, jacobian);
      return r;
    }

    dealii::Triangulation<3>         serial;
    std::unique_ptr<DistributedMesh> mesh;
    std::unique_ptr<SimplexSpace>    space;
    Timers                           timers;
    FluidParameters                  parameters;
    std::unique_ptr<FluidDynamics>   fluid;
  };

  // The pulmonary veins' R + L/Δt of the reference paper (0.025 + 2.083e-4/2e-4 mmHg s/mL) in
  // Pa s/m^3, and the aorta's R_upstream 0.07 mmHg s/mL.
  constexpr double Z_in = 1.0665 * 133.322e6, Z_out = 0.07 * 133.322e6;
  const std::vector<unsigned int> inlet{4}, outlet{5};
} // namespace

TEST(SectionImpedance, TheResidualTakesTheZeroDPressureAtTheIteratesFlux)
{
  Channel c;
  const std::vector<double> u = c.field(1.0);
  c.fluid->impose(c.owned_free(), u);
  const double F_in = c.fluid->flow_rate(inlet), F_out = c.fluid->flow_rate(outlet);
  ASSERT_GT(std::abs(F_in), 1e-7);
  // p0 was computed for fluxes other than the iterate's.
  const double p0_in = 2000, p0_out = 10000, F0_in = F_in + 2e-6, F0_out = F_out - 3e-6;
  c.fluid->set_section_pressure(inlet, p0_in, Z_in, F0_in);
  c.fluid->set_section_pressure(outlet, p0_out, Z_out, F0_out);
  const dealii::PETScWrappers::MPI::Vector implicit = c.residual_at(u);

  Channel plain;
  plain.fluid->set_section_pressure(4, p0_in + Z_in * (F_in - F0_in));
  plain.fluid->set_section_pressure(5, p0_out + Z_out * (F_out - F0_out));
  dealii::PETScWrappers::MPI::Vector difference = plain.residual_at(u);
  difference -= implicit;
  EXPECT_LT(difference.l2_norm(), 1e-12 * implicit.l2_norm());
}

namespace
{
  /// R(u + δ) - R(u) and the Jacobian at u applied to δ, sparse part and whole operator, with the
  /// sections' impedances Z.
  struct Derivatives
  {
    dealii::PETScWrappers::MPI::Vector fd, sparse, full;
    bool                               low_rank_active;
  };
  Derivatives derivatives(double Z_inlet, double Z_outlet)
  {
    Channel c;
    const std::vector<double> u = c.field(1.0), du = c.field(0.01);
    c.fluid->impose(c.owned_free(), u);
    c.fluid->set_section_pressure(inlet, 2000, Z_inlet, c.fluid->flow_rate(inlet));
    c.fluid->set_section_pressure(outlet, 10000, Z_outlet, c.fluid->flow_rate(outlet));
    CellMatrix jacobian(MPI_COMM_WORLD, c.space->owned(), c.fluid->cell_dofs(), c.fluid->dofs_per_cell(), 4);
    const dealii::PETScWrappers::MPI::Vector r0 = c.residual_at(u, &jacobian);
    std::vector<double> shifted(u);
    for (std::size_t i = 0; i < u.size(); ++i)
      shifted[i] += du[i];
    Derivatives d{c.residual_at(shifted), c.space->owned_vector(), c.space->owned_vector(),
                  c.fluid->low_rank().active && c.fluid->low_rank().u.size() == 2};
    d.fd -= r0;
    dealii::PETScWrappers::MPI::Vector delta = c.space->owned_vector();
    delta                                    = 0;
    const std::vector<PetscInt> free         = c.owned_free();
    for (std::size_t i = 0; i < free.size(); ++i)
      delta(free[i]) = du[i];
    delta.compress(dealii::VectorOperation::insert);
    check_petsc(MatMult(jacobian.petsc(), delta, d.sparse), "MatMult");
    LowRankOperator op;
    op.add(c.fluid->low_rank());
    check_petsc(MatMult(op.get(jacobian.petsc()), delta, d.full), "MatMult");
    return d;
  }
} // namespace

TEST(SectionImpedance, TheJacobianWithItsRankOneTermsIsTheResidualsDerivative)
{
  Derivatives with = derivatives(Z_in, Z_out), without = derivatives(0, 0);
  ASSERT_TRUE(with.low_rank_active);
  ASSERT_FALSE(without.low_rank_active);
  // The element's own semi-implicit Jacobian differs from its residual's change by 2e-6 here
  // (the same with Z = 0); what the impedance adds must be exact: the two misses are equal.
  dealii::PETScWrappers::MPI::Vector miss(with.fd), miss_without(without.fd), sparse_miss(with.fd);
  miss -= with.full;
  miss_without -= without.sparse;
  EXPECT_LT(miss_without.l2_norm(), 1e-5 * without.fd.l2_norm());
  miss -= miss_without;
  EXPECT_LT(miss.l2_norm(), 1e-10 * with.fd.l2_norm()) << "|fd| " << with.fd.l2_norm();
  // Without the term the derivative is wrong by far more: the test can tell.
  sparse_miss -= with.sparse;
  EXPECT_GT(sparse_miss.l2_norm(), 1e-3 * with.fd.l2_norm());
}
