#include "fluid_dynamics.h"

#include "checkpoint.h"

#include "errors.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

namespace heart::mechanics
{
  FluidDynamics::FluidDynamics(const SimplexSpace &space, const FluidParameters &parameters, Timers &timers)
    : space(space)
    , p(parameters)
    , timers(timers)
    , element(parameters.element)
    , velocity(3)
    , motion(3)
  {
    Timers::Scope scope(timers.section("fluid setup"));
    const auto &fe = space.fe();
    if (fe.n_components() != 4 || fe.degree != 1)
      throw RunError("FluidDynamics: needs a P1 space with 4 components");
    for (unsigned int i = 0; i < VmsLesElement::n_dofs; ++i)
      if (fe.system_to_component_index(i) != std::make_pair(i % 4, i / 4))
        throw RunError("FluidDynamics: the P1-P1 DoFs of a cell are not numbered vertex by vertex");
    std::vector<dealii::types::global_dof_index> local(VmsLesElement::n_dofs);
    const dealii::IndexSet &relevant = space.relevant();
    for (const auto &cell : space.dofs().active_cell_iterators())
      if (cell->is_locally_owned())
      {
        cells.push_back(cell);
        cell->get_dof_indices(local);
        for (const auto dof : local)
        {
          dofs.push_back(dof);
          positions.push_back(unsigned(relevant.index_within_set(dof)));
        }
        reference.push_back({{cell->vertex(0), cell->vertex(1), cell->vertex(2), cell->vertex(3)}});
      }
    u            = space.owned_vector();
    ghosted      = space.ghosted_vector();
    old          = space.ghosted_vector();
    extrapolated = space.ghosted_vector();
    space.gather(ghosted, gathered_u);
    displacement.assign(4 * cells.size(), dealii::Tensor<1, 3>());
    mesh_velocity.assign(4 * cells.size(), dealii::Tensor<1, 3>());
    velocity.initialize("x,y,z,t", p.velocity_function, {}, true);
    if (!p.mesh_motion.empty())
    {
      motion.initialize("x,y,z,t", p.mesh_motion, {}, true);
      motion_space = std::make_unique<SimplexSpace>(space.mesh(), 1, 3);
      motion.set_time(0);
      for (unsigned int k = 0; k < cells.size(); ++k)
        for (unsigned int v = 0; v < 4; ++v)
          for (unsigned int c = 0; c < 3; ++c)
            displacement[4 * k + v][c] = motion.value(reference[k][v], c);
    }
    for (const auto &[id, expression] : p.pressure_boundaries)
    {
      section_pressure[id] = 0;
      if (p.circulation_sections.count(id))
        continue; // set by the driver from circulation_solver's p_in and p_out
      pressures[id] = std::make_unique<dealii::FunctionParser<1>>(1);
      pressures[id]->initialize("unused_x,t", expression, {}, true); // a function of t alone
    }
    find_faces();
    find_dirichlet_dofs();
    // d_ALE(X, 0) at the wall vertices: the first step's wall velocity starts from it.
    for (Constraint &c : constraints)
      if (c.wall && !p.mesh_motion.empty())
        c.displacement = motion.value(c.x, c.component);
  }

  void FluidDynamics::find_faces()
  {
    std::set<unsigned int> found;
    for (unsigned int k = 0; k < cells.size(); ++k)
      for (const unsigned int f : cells[k]->face_indices())
      {
        if (!cells[k]->face(f)->at_boundary())
          continue;
        Face face{k, {}, cells[k]->face(f)->boundary_id()};
        for (unsigned int w = 0; w < 3; ++w)
          for (unsigned int v = 0; v < 4; ++v)
            if (cells[k]->vertex_index(v) == cells[k]->face(f)->vertex_index(w))
              face.vertex[w] = v;
        faces.push_back(face);
        found.insert(face.id);
      }
    // Every boundary id the parameters name must exist in the mesh.
    std::vector<unsigned int> named = p.walls;
    named.insert(named.end(), p.velocity_boundaries.begin(), p.velocity_boundaries.end());
    for (const auto &[id, expression] : p.pressure_boundaries)
      named.push_back(id);
    if (p.force_boundary >= 0)
      named.push_back(unsigned(p.force_boundary));
    for (const unsigned int id : named)
      if (dealii::Utilities::MPI::max(int(found.count(id)), space.comm()) == 0)
        throw InputError("fluid mesh: no boundary face carries the id " + std::to_string(id) +
                         " named in Mechanics/Fluid (common/mesh_tags.h)");
    // A boundary face without a condition would be a silent zero-traction section; the force
    // boundary is a measurement, not a condition.
    std::set<unsigned int> conditioned(named.begin(), named.end());
    if (p.force_boundary >= 0 && std::count(named.begin(), named.end(), unsigned(p.force_boundary)) == 1)
      conditioned.erase(unsigned(p.force_boundary));
    int                    unconditioned = -1;
    for (const unsigned int id : found)
      if (!conditioned.count(id))
        unconditioned = int(id);
    unconditioned = dealii::Utilities::MPI::max(unconditioned, space.comm());
    if (unconditioned >= 0)
      throw InputError("fluid mesh: the boundary id " + std::to_string(unconditioned) +
                       " has no condition in Mechanics/Fluid (Wall, Velocity or Pressure boundaries)");
  }

  void FluidDynamics::find_dirichlet_dofs()
  {
    // A vertex's DoFs may belong to this rank while all its boundary faces are on another's
    // cells: the ghost cells' faces are searched too.
    const dealii::IndexSet &owned = space.owned();
    std::set<PetscInt>      seen, forced[3];
    std::vector<dealii::types::global_dof_index> local(VmsLesElement::n_dofs);
    // Walls first: a vertex on a wall and on an inflow section (its rim) is a wall vertex.
    for (const bool walls : {true, false})
      space.for_each_boundary_vertex(walls ? p.walls : p.velocity_boundaries,
                                     [&](const auto &cell, unsigned int v, unsigned int id) {
                                       cell->get_dof_indices(local);
                                       for (unsigned int c = 0; c < 3; ++c)
                                       {
                                         const auto dof = local[4 * v + c];
                                         if (!owned.is_element(dof))
                                           continue;
                                         if (seen.insert(PetscInt(dof)).second)
                                           constraints.push_back({PetscInt(dof), c, cell->vertex(v), walls});
                                         if (int(id) == p.force_boundary)
                                           forced[c].insert(PetscInt(dof));
                                       }
                                     });
    for (const Constraint &c : constraints)
      dirichlet.push_back(c.dof);
    for (unsigned int c = 0; c < 3; ++c)
      force_dofs[c].assign(forced[c].begin(), forced[c].end());
  }

  void FluidDynamics::set_velocity(dealii::Function<3> &u0)
  {
    u0.set_time(time);
    for (unsigned int k = 0; k < cells.size(); ++k)
    {
      const VmsLesElement::Vertices x = vertices(k);
      for (unsigned int v = 0; v < 4; ++v)
        for (unsigned int c = 0; c < 3; ++c)
          if (space.owned().is_element(dofs[16 * k + 4 * v + c]))
            u(dofs[16 * k + 4 * v + c]) = u0.value(dealii::Point<3>(x[v][0], x[v][1], x[v][2]), c);
    }
    u.compress(dealii::VectorOperation::insert);
    ghosted = u;
    space.gather(ghosted, gathered_u);
    old     = ghosted;
  }

  void FluidDynamics::save(CheckpointWriter &out) const
  {
    space.save(out, "fluid u and p", u);
    // d_ALE^n at every cell's vertices, named by the mesh vertex (a vertex of several cells
    // comes once per cell, with the same value): ale_solver's lifting, from which the next
    // step's u_ALE is taken.
    std::vector<double> d;
    d.reserve(3 * displacement.size());
    for (const auto &x : displacement)
      d.insert(d.end(), {x[0], x[1], x[2]});
    out.add_field("fluid d_ALE", cell_vertex_ids(), d, 3);
  }

  const std::vector<std::uint64_t> &FluidDynamics::cell_vertex_ids() const
  {
    if (vertex_ids.empty())
      for (unsigned int k = 0; k < cells.size(); ++k)
        for (unsigned int v = 0; v < 4; ++v)
          vertex_ids.push_back(space.mesh().cell_vertices(cells[k]->id().get_coarse_cell_id())[v]);
    return vertex_ids;
  }

  void FluidDynamics::restore(const CheckpointReader &in, double t)
  {
    space.restore(in, "fluid u and p", u);
    ghosted = u;
    space.gather(ghosted, gathered_u);
    old  = ghosted;
    time = t;
    if (p.mesh_motion.empty())
    {
      const std::vector<double> d = in.get_field("fluid d_ALE", cell_vertex_ids(), 3);
      for (std::size_t i = 0; i < displacement.size(); ++i)
        for (unsigned int c = 0; c < 3; ++c)
          displacement[i][c] = d[3 * i + c];
      return;
    }
    // d_ALE^n, from which the next step's u_ALE is taken.
    motion.set_time(t);
    for (unsigned int k = 0; k < cells.size(); ++k)
      for (unsigned int v = 0; v < 4; ++v)
        for (unsigned int c = 0; c < 3; ++c)
          displacement[4 * k + v][c] = motion.value(reference[k][v], c);
    for (Constraint &c : constraints)
      if (c.wall)
        c.displacement = motion.value(c.x, c.component);
  }

  void FluidDynamics::begin_step(double t)
  {
    Timers::Scope scope(timers.section("fluid step set-up"));
    time = t;
    std::string bad_data;
    // The semi-implicit scheme's extrapolated state is u^n (BDF1; Forti & Dedè 2015).
    extrapolated = old;
    velocity.set_time(t);
    motion.set_time(t);
    if (!p.mesh_motion.empty())
    {
      std::vector<dealii::Tensor<1, 3>> d(displacement.size());
      for (unsigned int k = 0; k < cells.size(); ++k)
        for (unsigned int v = 0; v < 4; ++v)
        {
          const dealii::Point<3> &X = reference[k][v];
          for (unsigned int c = 0; c < 3; ++c)
            d[4 * k + v][c] = motion.value(X, c);
          if (!std::isfinite(d[4 * k + v].norm()))
            bad_data = "Mechanics/Fluid/Mesh motion is not finite at " + position_text(X) + ", t = " + std::to_string(t) + " s";
        }
      set_mesh_displacement(d);
    }
    for (Constraint &c : constraints)
    {
      double value = 0;
      if (!c.wall)
        value = velocity.value(c.x, c.component);
      else if (!p.mesh_motion.empty())
      {
        // u = u_ALE on a wall: the mesh velocity at this vertex.
        const double now = motion.value(c.x, c.component);
        value            = (now - c.displacement) / p.element.dt;
        c.displacement   = now;
      }
      if (!std::isfinite(value))
        bad_data = "Mechanics/Fluid/" + std::string(c.wall ? "Mesh motion" : "Velocity function") + " is not finite at " +
                   position_text(c.x) + ", t = " + std::to_string(t) + " s";
      u(c.dof) = value;
    }
    u.compress(dealii::VectorOperation::insert);
    ghosted = u;
    space.gather(ghosted, gathered_u);
    for (auto &[id, f] : pressures)
    {
      f->set_time(t);
      section_pressure[id] = f->value(dealii::Point<1>());
      if (!std::isfinite(section_pressure[id]))
        bad_data = "Mechanics/Fluid/Pressure boundaries: p_N of id " + std::to_string(id) + " is not finite at t = " +
                   std::to_string(t) + " s";
    }
    // Every rank reaches this reduction; the first rank with bad data names it.
    if (dealii::Utilities::MPI::max(int(!bad_data.empty()), space.comm()))
      throw RunError("fluid: " + (bad_data.empty() ? std::string("boundary data not finite on another rank") : bad_data));
  }

  VmsLesElement::Vertices FluidDynamics::vertices(unsigned int k) const
  {
    VmsLesElement::Vertices x;
    for (unsigned int v = 0; v < 4; ++v)
      for (unsigned int c = 0; c < 3; ++c)
        x[v][c] = reference[k][v][c] + displacement[4 * k + v][c];
    return x;
  }

  void FluidDynamics::cell_values(const std::vector<double> &gathered, unsigned int k, VmsLesElement::Vector &out) const
  {
    for (unsigned int i = 0; i < VmsLesElement::n_dofs; ++i)
      out[i] = gathered[positions[16 * k + i]];
  }

  std::array<double, 3> FluidDynamics::area_normal(const Face &face, const VmsLesElement::Vertices &x) const
  {
    // The face's vertices and the cell's fourth, which lies on the inner side.
    unsigned int inner = 6 - face.vertex[0] - face.vertex[1] - face.vertex[2];
    const auto  &a = x[face.vertex[0]], &b = x[face.vertex[1]], &c = x[face.vertex[2]], &d = x[inner];
    std::array<double, 3> e1, e2, n;
    for (unsigned int i = 0; i < 3; ++i)
      e1[i] = b[i] - a[i], e2[i] = c[i] - a[i];
    n = {{0.5 * (e1[1] * e2[2] - e1[2] * e2[1]), 0.5 * (e1[2] * e2[0] - e1[0] * e2[2]),
          0.5 * (e1[0] * e2[1] - e1[1] * e2[0])}};
    const double towards_inside = n[0] * (d[0] - a[0]) + n[1] * (d[1] - a[1]) + n[2] * (d[2] - a[2]);
    if (towards_inside > 0)
      for (double &component : n)
        component = -component;
    return n;
  }

  double FluidDynamics::assemble(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian)
  {
    return assemble_residual(residual, jacobian, true);
  }

  double FluidDynamics::assemble_residual(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian,
                                          bool constrain)
  {
    Timers::Scope scope(timers.section(assembly_timer(jacobian)));
    residual                   = 0;
    const std::string inverted = add_cell_terms(residual, jacobian, BlockPlacement());
    const double      norm     = finish_assembly(residual, jacobian, dirichlet, constrain, "fluid", inverted, when());
    if (jacobian && impedance.active)
      heart::constrain(impedance, dirichlet);
    return norm;
  }

  std::string FluidDynamics::when() const { return "at t = " + std::to_string(time) + " s"; }

  std::string FluidDynamics::assembly_timer(const CellMatrix *jacobian)
  {
    return jacobian ? "fluid assembly (residual + Jacobian)" : "fluid assembly (residual)";
  }

  std::string FluidDynamics::add_cells(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian,
                                       const BlockPlacement &placement)
  {
    Timers::Scope scope(timers.section(assembly_timer(jacobian)));
    return add_cell_terms(residual, jacobian, placement);
  }

  std::string FluidDynamics::add_cell_terms(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian,
                                            const BlockPlacement &placement)
  {
    space.gather(old, gathered_old);
    space.gather(extrapolated, gathered_w);
    update_impedance_sections(residual, jacobian != nullptr, placement);
    VmsLesElement::State  s;
    VmsLesElement::Vector R;
    auto                  K = std::make_unique<VmsLesElement::Matrix>();
    std::string inverted;
    auto        face = faces.begin();
    auto        in_band = band.begin();
    for (unsigned int k = 0; k < cells.size(); ++k)
    {
      const VmsLesElement::Vertices x = vertices(k);
      cell_values(gathered_u, k, s.u);
      cell_values(gathered_old, k, s.u_old);
      cell_values(gathered_w, k, s.w);
      for (unsigned int v = 0; v < 4; ++v)
        for (unsigned int c = 0; c < 3; ++c)
          s.u_ale[4 * v + c] = mesh_velocity[4 * k + v][c];
      const BandCell *valve = in_band != band.end() && in_band->cell == k ? &*in_band : nullptr;
      s.resistance          = valve ? valve->resistance : 0.0;
      s.resistive_forcing   = valve ? valve->forcing : std::array<double, 3>{};
      if (!(element.evaluate(x, s, R, jacobian ? K.get() : nullptr) > 0))
      {
        // Recorded, not thrown: every rank must reach the collective end of the assembly.
        if (inverted.empty())
          inverted = "inverted fluid element at " + position_text(cells[k]->center()) + " (reference position)";
        R.fill(0);
        for (auto &row : *K)
          row.fill(0);
      }
      // The valves' resistance (R/ε) δ_ε(φ) (u - u_ALE)·v, Galerkin only (not in the fine scales).
      if (valve)
      {
        for (unsigned int a = 0; a < 4; ++a)
          for (unsigned int c = 0; c < 3; ++c)
          {
            R[4 * a + c] -= valve->F[3 * a + c];
            for (unsigned int b = 0; b < 4; ++b)
            {
              R[4 * a + c] += valve->M[4 * a + b] * (s.u[4 * b + c] - s.u_ale[4 * b + c]);
              if (jacobian)
                (*K)[4 * a + c][4 * b + c] += valve->M[4 * a + b];
            }
          }
        ++in_band;
      }
      for (; face != faces.end() && face->cell == k; ++face)
      {
        const auto section = section_pressure.find(face->id);
        if (section != section_pressure.end())
          element.add_neumann_face(face->vertex, area_normal(*face, x), section->second, p.backflow_beta, s.u, s.w, R,
                                   jacobian ? K.get() : nullptr);
      }
      placement.add_cell(k, VmsLesElement::n_dofs, &dofs[16 * k], R.data(), &(*K)[0][0], residual, jacobian);
    }
    return inverted;
  }

  unsigned long FluidDynamics::update_valve_band(const std::vector<RiisValve> &valves, const std::vector<double> &rates)
  {
    Timers::Scope scope(timers.section("valve signed distance and band"));
    band.clear();
    for (unsigned int k = 0; k < cells.size(); ++k)
    {
      BandCell                      b{k, {}, {}, 0, {}};
      const VmsLesElement::Vertices x    = vertices(k);
      bool                          near = false;
      // A cell near two valves gets both terms.
      for (std::size_t v = 0; v < valves.size(); ++v)
        near = valves[v].add_cell_matrix(x, b.M, rates.empty() ? 0.0 : rates[v], &b.F) || near;
      if (!near)
        continue;
      // Σ_ab M_ab = ∫ σ dx and Σ_a F_a = ∫ σ u_Γ dx (the N_a sum to 1): the cell means.
      const double V = VmsLesElement::volume(x);
      for (const double m : b.M)
        b.resistance += m / V;
      for (unsigned int a = 0; a < 4; ++a)
        for (unsigned int c = 0; c < 3; ++c)
          b.forcing[c] += b.F[3 * a + c] / V;
      band.push_back(b);
    }
    return dealii::Utilities::MPI::sum((unsigned long)band.size(), space.comm());
  }

  std::vector<Point3> FluidDynamics::mesh_displacement_at(const std::vector<Point3> &X) const
  {
    std::vector<Point3> d(X.size(), Point3{{0, 0, 0}});
    if (!p.mesh_motion.empty())
    {
      for (std::size_t i = 0; i < X.size(); ++i)
        for (unsigned int c = 0; c < 3; ++c)
          d[i][c] = motion.value(dealii::Point<3>(X[i][0], X[i][1], X[i][2]), c);
      return d;
    }
    auto located = held.find(X);
    if (located == held.end())
      located = held.emplace(X, locate_in_cells(X)).first;
    std::vector<double> sum(3 * X.size(), 0.0);
    for (std::size_t i = 0; i < X.size(); ++i)
      if (const HeldPoint &h = located->second[i]; h.cell >= 0)
        for (unsigned int v = 0; v < 4; ++v)
          for (unsigned int c = 0; c < 3; ++c)
            sum[3 * i + c] += h.lambda[v] * displacement[4 * std::size_t(h.cell) + v][c] / h.share;
    dealii::Utilities::MPI::sum(sum, space.comm(), sum);
    for (std::size_t i = 0; i < X.size(); ++i)
      for (unsigned int c = 0; c < 3; ++c)
        d[i][c] = sum[3 * i + c];
    return d;
  }

  std::vector<FluidDynamics::HeldPoint> FluidDynamics::locate_in_cells(const std::vector<Point3> &X) const
  {
    // Each point goes to the cell whose smallest barycentric coordinate is largest: the cell
    // that holds it, or for a point just outside the discrete wall (a valve's rim), the nearest
    // one, from which d_ALE is extrapolated linearly.
    std::vector<HeldPoint> found(X.size());
    std::vector<double>    inside(X.size(), -std::numeric_limits<double>::max());
    for (unsigned int k = 0; k < cells.size(); ++k)
    {
      const auto &x = reference[k];
      dealii::Tensor<2, 3> J;
      for (unsigned int a = 0; a < 3; ++a)
        for (unsigned int c = 0; c < 3; ++c)
          J[c][a] = x[a + 1][c] - x[0][c];
      const dealii::Tensor<2, 3> Jinv = dealii::invert(J);
      for (std::size_t i = 0; i < X.size(); ++i)
      {
        dealii::Tensor<1, 3> r;
        for (unsigned int c = 0; c < 3; ++c)
          r[c] = X[i][c] - x[0][c];
        const dealii::Tensor<1, 3> l = Jinv * r;
        const std::array<double, 4> lambda = {{1 - l[0] - l[1] - l[2], l[0], l[1], l[2]}};
        const double smallest = *std::min_element(lambda.begin(), lambda.end());
        if (smallest > inside[i])
        {
          inside[i]       = smallest;
          found[i].cell   = int(k);
          found[i].lambda = lambda;
        }
      }
    }
    // The best cell over all ranks; ranks that tie (a point on their shared face) share it.
    std::vector<double> best(inside);
    dealii::Utilities::MPI::max(best, space.comm(), best);
    std::vector<double> holders(X.size(), 0.0);
    for (std::size_t i = 0; i < X.size(); ++i)
      if (found[i].cell >= 0 && inside[i] >= best[i] - 1e-12)
        holders[i] = 1;
      else
        found[i].cell = -1;
    dealii::Utilities::MPI::sum(holders, space.comm(), holders);
    for (std::size_t i = 0; i < X.size(); ++i)
    {
      if (best[i] < -0.5)
        throw RunError("fluid: the point " + position_text(dealii::Point<3>(X[i][0], X[i][1], X[i][2])) +
                       " that follows the mesh motion lies outside the fluid domain");
      found[i].share = holders[i];
    }
    return found;
  }

  double FluidDynamics::mean_pressure_in(const CaseControlVolume &volume) const
  {
    double integral = 0, measure = 0;
    for (unsigned int k = 0; k < cells.size(); ++k)
    {
      const VmsLesElement::Vertices x  = vertices(k);
      const double                  dV = VmsLesElement::volume(x) / 4;
      for (const auto &lambda : VmsLesElement::quadrature)
      {
        double point[3] = {0, 0, 0}, pressure = 0;
        for (unsigned int v = 0; v < 4; ++v)
        {
          for (unsigned int c = 0; c < 3; ++c)
            point[c] += lambda[v] * x[v][c];
          pressure += lambda[v] * value(k, 4 * v + 3);
        }
        const double r = std::hypot(point[0] - volume.centre[0], point[1] - volume.centre[1], point[2] - volume.centre[2]);
        if (r < volume.radius)
          integral += pressure * dV, measure += dV;
      }
    }
    integral = dealii::Utilities::MPI::sum(integral, space.comm());
    measure  = dealii::Utilities::MPI::sum(measure, space.comm());
    if (!(measure > 0))
      throw RunError("fluid: the control volume " + volume.name + " (centre " +
                     position_text(dealii::Point<3>(volume.centre[0], volume.centre[1], volume.centre[2])) +
                     ", radius " + std::to_string(volume.radius) + " m) holds no blood");
    return integral / measure;
  }

  void FluidDynamics::update(const dealii::PETScWrappers::MPI::Vector &increment)
  {
    u += increment;
    ghosted = u;
    space.gather(ghosted, gathered_u);
  }

  void FluidDynamics::accept_step() { old = ghosted; }

  void FluidDynamics::impose(const std::vector<PetscInt> &owned_dofs, const std::vector<double> &values)
  {
    for (std::size_t i = 0; i < owned_dofs.size(); ++i)
      u(owned_dofs[i]) = values[i];
    u.compress(dealii::VectorOperation::insert);
    ghosted = u;
    space.gather(ghosted, gathered_u);
  }

  void FluidDynamics::set_mesh_displacement(const std::vector<dealii::Tensor<1, 3>> &d)
  {
    if (d.size() != displacement.size())
      throw RunError("fluid: a mesh displacement of " + std::to_string(d.size()) + " cell vertices for " +
                     std::to_string(displacement.size()));
    for (std::size_t i = 0; i < d.size(); ++i)
    {
      mesh_velocity[i] = (d[i] - displacement[i]) / p.element.dt;
      displacement[i]  = d[i];
    }
    lifted = lifted || p.mesh_motion.empty();
  }

  void FluidDynamics::set_section_pressure(const std::vector<unsigned int> &ids, double p0, double Z, double F0)
  {
    // A negative impedance would make the term anti-dissipative, and an id in two groups would
    // get one pressure but two Jacobian terms.
    if (!(Z >= 0) || !std::isfinite(p0) || !std::isfinite(F0))
      throw RunError("fluid: section pressure " + std::to_string(p0) + " Pa with dp/dF = " + std::to_string(Z) +
                     " Pa s/m^3 at the flux " + std::to_string(F0) + " m^3/s: needs finite values and dp/dF >= 0");
    if (ids.empty())
      return;
    for (const auto &group : impedance_sections)
      if (group.ids != ids)
        for (const unsigned int id : ids)
          if (std::find(group.ids.begin(), group.ids.end(), id) != group.ids.end())
            throw RunError("fluid: the section " + std::to_string(id) + " is in two groups of a 0D pressure");
    for (auto &group : impedance_sections)
      if (group.ids == ids)
      {
        group = {ids, p0, Z, F0};
        return;
      }
    impedance_sections.push_back({ids, p0, Z, F0});
  }

  void FluidDynamics::update_impedance_sections(const dealii::PETScWrappers::MPI::Vector &layout, bool jacobian,
                                                const BlockPlacement &placement)
  {
    if (jacobian)
    {
      impedance.u.clear();
      impedance.v.clear();
    }
    for (const auto &group : impedance_sections)
    {
      const double pressure = group.p0 + group.Z * (flow_rate(group.ids) - group.F0);
      for (const unsigned int id : group.ids)
        section_pressure[id] = pressure;
      if (!jacobian || !(group.Z > 0))
        continue;
      // Rows b placed as the cells' residuals, columns b as their Jacobian columns (with the
      // placement's factors: a monolithic FSI's Σ velocities are its wall's (d - d^n)/Δt).
      dealii::PETScWrappers::MPI::Vector rows(layout), columns(layout);
      rows    = 0;
      columns = 0;
      for (const Face &face : faces)
      {
        if (std::find(group.ids.begin(), group.ids.end(), face.id) == group.ids.end())
          continue;
        const auto            n = area_normal(face, vertices(face.cell));
        VmsLesElement::Vector b{};
        for (const unsigned int v : face.vertex)
          for (unsigned int c = 0; c < 3; ++c)
            b[4 * v + c] = n[c] / 3;
        const std::size_t                      k    = face.cell;
        const dealii::types::global_dof_index *own  = &dofs[16 * k];
        const dealii::types::global_dof_index *cols = placement.dofs.empty() ? own : placement.dofs.data() + 16 * k;
        placement.add_cell(unsigned(k), VmsLesElement::n_dofs, own, b.data(), nullptr, rows, nullptr);
        for (unsigned int i = 0; i < VmsLesElement::n_dofs; ++i)
          b[i] *= placement.column_factor.empty() ? 1.0 : placement.column_factor[16 * k + i];
        columns.add(VmsLesElement::n_dofs, cols, b.data());
      }
      rows.compress(dealii::VectorOperation::add);
      columns.compress(dealii::VectorOperation::add);
      rows *= group.Z;
      impedance.u.push_back(std::move(rows));
      impedance.v.push_back(std::move(columns));
    }
    if (jacobian)
      impedance.active = !impedance.u.empty();
  }

  double FluidDynamics::flow_rate(const std::vector<unsigned int> &ids) const
  {
    // One reduction for the group: it is evaluated at every Newton iterate.
    double flow = 0;
    for (const Face &face : faces)
      if (std::find(ids.begin(), ids.end(), face.id) != ids.end())
      {
        const auto n = area_normal(face, vertices(face.cell));
        // P1: the face mean of u - u_ALE is the mean of its vertices' values.
        for (const unsigned int v : face.vertex)
          for (unsigned int c = 0; c < 3; ++c)
            flow += n[c] / 3 * (value(face.cell, 4 * v + c) - mesh_velocity[4 * face.cell + v][c]);
      }
    return dealii::Utilities::MPI::sum(flow, space.comm());
  }

  double FluidDynamics::flow_rate(unsigned int id) const { return flow_rate(std::vector<unsigned int>{id}); }

  double FluidDynamics::mean_pressure(unsigned int id) const
  {
    double integral = 0, area = 0;
    for (const Face &face : faces)
      if (face.id == id)
      {
        const auto   n = area_normal(face, vertices(face.cell));
        const double a = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (const unsigned int v : face.vertex)
          integral += a / 3 * value(face.cell, 4 * v + 3);
        area += a;
      }
    return dealii::Utilities::MPI::sum(integral, space.comm()) / dealii::Utilities::MPI::sum(area, space.comm());
  }

  void FluidDynamics::track(const std::vector<dealii::Point<3>> &points)
  {
    probes = locate_points(space.dofs(), space.mapping(), points);
  }

  std::vector<double> FluidDynamics::pressure_at_points() const
  {
    std::vector<double> values(probes.size(), 0.0);
    for (std::size_t k = 0; k < probes.size(); ++k)
      if (probes[k].mine)
        for (unsigned int i = 0; i < VmsLesElement::n_dofs; ++i)
          if (i % 4 == 3)
            values[k] += ghosted(probes[k].dofs[i]) * space.fe().shape_value(i, probes[k].unit);
    MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_DOUBLE, MPI_SUM, space.comm());
    return values;
  }

  std::array<double, 3> FluidDynamics::force()
  {
    dealii::PETScWrappers::MPI::Vector residual = space.owned_vector();
    assemble_residual(residual, nullptr, false);
    std::array<double, 3> force{};
    for (unsigned int c = 0; c < 3; ++c)
    {
      for (const PetscInt dof : force_dofs[c])
        force[c] -= residual(dof);
      force[c] = dealii::Utilities::MPI::sum(force[c], space.comm());
    }
    return force;
  }

  std::pair<double, double> FluidDynamics::velocity_error(dealii::Function<3> &exact) const
  {
    exact.set_time(time);
    // The element's rule: exact for the P1 part of the error.
    const auto &lambda  = VmsLesElement::quadrature;
    double      squared = 0, largest = 0;
    for (unsigned int k = 0; k < cells.size(); ++k)
    {
      const VmsLesElement::Vertices x      = vertices(k);
      const double                  volume = VmsLesElement::volume(x);
      for (unsigned int q = 0; q < 4; ++q)
      {
        dealii::Point<3> point;
        for (unsigned int v = 0; v < 4; ++v)
          for (unsigned int c = 0; c < 3; ++c)
            point[c] += lambda[q][v] * x[v][c];
        for (unsigned int c = 0; c < 3; ++c)
        {
          double uh = 0;
          for (unsigned int v = 0; v < 4; ++v)
            uh += lambda[q][v] * value(k, 4 * v + c);
          squared += volume / 4 * std::pow(uh - exact.value(point, c), 2);
        }
      }
      for (unsigned int v = 0; v < 4; ++v)
        for (unsigned int c = 0; c < 3; ++c)
          largest = std::max(largest, std::abs(value(k, 4 * v + c) -
                                               exact.value(dealii::Point<3>(x[v][0], x[v][1], x[v][2]), c)));
    }
    return {std::sqrt(dealii::Utilities::MPI::sum(squared, space.comm())),
            dealii::Utilities::MPI::max(largest, space.comm())};
  }

  std::pair<double, double> FluidDynamics::divergence_and_volume() const
  {
    double divergence = 0, volume = 0;
    for (unsigned int k = 0; k < cells.size(); ++k)
    {
      const VmsLesElement::Vertices x = vertices(k);
      // ∫ ∇·u = ∮ u·n over the four faces (P1: the face means).
      double flux = 0;
      for (unsigned int f = 0; f < 4; ++f)
      {
        Face face{k, {{(f + 1) % 4, (f + 2) % 4, (f + 3) % 4}}, 0};
        const auto n = area_normal(face, x);
        for (const unsigned int v : face.vertex)
          for (unsigned int c = 0; c < 3; ++c)
            flux += n[c] / 3 * value(k, 4 * v + c);
      }
      divergence += std::abs(flux);
      volume += VmsLesElement::volume(x);
    }
    return {dealii::Utilities::MPI::sum(divergence, space.comm()), dealii::Utilities::MPI::sum(volume, space.comm())};
  }

  std::vector<double> FluidDynamics::volumes_of(const std::vector<unsigned int> &materials) const
  {
    std::vector<double> volume(materials.size(), 0.0);
    for (unsigned int k = 0; k < cells.size(); ++k)
    {
      const auto m = std::find(materials.begin(), materials.end(), cells[k]->material_id());
      if (m != materials.end())
        volume[m - materials.begin()] += VmsLesElement::volume(vertices(k));
    }
    std::vector<double> total(materials.size());
    dealii::Utilities::MPI::sum(volume, space.comm(), total);
    return total;
  }

  std::string FluidDynamics::write(const std::string &dir, const std::string &name, unsigned int index, double t) const
  {
    Timers::Scope scope(timers.section("output"));
    std::vector<std::string> names = {"velocity", "velocity", "velocity", "pressure"};
    if (!motion_space)
      return space.write(dir, name, index, t, {{&ghosted, names}});
    // d_ALE on its own P1 vector space, vertex by vertex as in the cells.
    dealii::PETScWrappers::MPI::Vector d = motion_space->owned_vector();
    std::vector<dealii::types::global_dof_index> local(12);
    unsigned int                                 k = 0;
    for (const auto &cell : motion_space->dofs().active_cell_iterators())
      if (cell->is_locally_owned())
      {
        cell->get_dof_indices(local);
        for (unsigned int i = 0; i < 12; ++i)
          if (motion_space->owned().is_element(local[i]))
            d(local[i]) = displacement[4 * k + i / 3][i % 3];
        ++k;
      }
    d.compress(dealii::VectorOperation::insert);
    dealii::PETScWrappers::MPI::Vector ghosted_d = motion_space->ghosted_vector();
    ghosted_d                                    = d;
    // Two DoF handlers cannot share one DataOut: the motion goes to its own series.
    motion_space->write(dir, name + "_mesh", index, t, {{&ghosted_d, std::vector<std::string>(3, "mesh_displacement")}});
    return space.write(dir, name, index, t, {{&ghosted, names}});
  }
} // namespace heart::mechanics
