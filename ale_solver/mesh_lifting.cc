#include "mesh_lifting.h"

#include "checkpoint.h"

#include "errors.h"

#include <deal.II/dofs/dof_tools.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

namespace heart::ale
{
  MeshLifting::MeshLifting(const SimplexSpace &space, const AleParameters &parameters, Timers &timers)
    : space(space)
    , p(parameters)
    , timers(timers)
    , wall_function(3)
  {
    Timers::Scope scope(timers.section("ale setup"));
    if (space.fe().n_components() != 3 || space.fe().degree != 1)
      throw RunError("MeshLifting: needs a P1 space with 3 components");
    for (unsigned int i = 0; i < 12; ++i)
      if (space.fe().system_to_component_index(i) != std::make_pair(i % 3, i / 3))
        throw RunError("MeshLifting: the P1 DoFs of a cell are not numbered vertex by vertex");
    std::vector<dealii::types::global_dof_index> cell_dofs_here(12);
    const dealii::IndexSet                       &relevant = space.relevant();
    for (const auto &cell : space.dofs().active_cell_iterators())
      if (cell->is_locally_owned())
      {
        cell->get_dof_indices(cell_dofs_here);
        for (const auto dof : cell_dofs_here)
        {
          dofs.push_back(dof);
          positions.push_back(unsigned(relevant.index_within_set(dof)));
        }
        std::array<Tensor<1, 3>, 4> x;
        for (unsigned int v = 0; v < 4; ++v)
          for (unsigned int c = 0; c < 3; ++c)
            x[v][c] = cell->vertex(v)[c];
        reference.push_back(x);
        reference_cells.emplace_back(x);
        in_cavity.push_back(p.cavity_subdomain == 0 || cell->material_id() == p.cavity_subdomain);
      }
    // The owned DoFs come in (x, y, z) triples of one vertex: the rigid-body modes of GAMG.
    std::map<dealii::types::global_dof_index, dealii::Point<3>> support;
    dealii::DoFTools::map_dofs_to_support_points(space.mapping(), space.dofs(), support);
    const dealii::IndexSet &owned = space.owned();
    for (std::size_t i = 0; i < owned.n_elements(); i += 3)
    {
      const auto dof = owned.nth_index_in_set(i);
      if (i + 2 >= owned.n_elements() || support.at(dof).distance(support.at(dof + 2)) > 0)
        throw RunError("ale: the displacement DoFs are not numbered vertex by vertex");
      nodes.push_back(support.at(dof));
    }
    d                = space.owned_vector();
    accepted         = space.owned_vector();
    previous         = space.owned_vector();
    masked           = space.owned_vector();
    magnitude        = space.owned_vector();
    ghosted          = space.ghosted_vector();
    ghosted_accepted = space.ghosted_vector();
    space.gather(ghosted, gathered);
    space.gather(ghosted_accepted, gathered_base);
    cells = reference_cells;
    // V_0 of the stiffening: the mean reference cell volume, so that k is about 1.
    double volume = 0;
    for (const auto &c : reference_cells)
      volume += c.volume;
    const double total = dealii::Utilities::MPI::sum(volume, space.comm());
    const double count = dealii::Utilities::MPI::sum(double(reference_cells.size()), space.comm());
    const VolumeStiffening stiffening{p.choice.stiffening, total / count};
    harmonic = HarmonicLifting(stiffening);
    elastic  = LinearElasticLifting(stiffening, p.poisson_ratio);
    if (dealii::Utilities::MPI::sum(std::count(in_cavity.begin(), in_cavity.end(), 1), space.comm()) == 0)
      throw InputError("fluid mesh: no cell carries the material id " + std::to_string(p.cavity_subdomain) +
                       " of ALE/Cavity subdomain (common/mesh_tags.h: 11 LV, 12 LA, 13 aorta, 14 ring)");
    wall_function.initialize("x,y,z,t", p.boundary_displacement, {}, true);
    find_constraints();
    list_vertices();
  }

  void MeshLifting::find_constraints()
  {
    // A vertex's DoFs may belong to this rank while all its boundary faces are on another's
    // cells: the ghost cells' faces are searched too. Moving boundaries first: a vertex on
    // the wall and on a section (the rim) follows the wall.
    const dealii::IndexSet &owned = space.owned();
    std::set<PetscInt>      seen;
    std::set<unsigned int>  found;
    std::vector<dealii::types::global_dof_index> cell_dofs_here(12);
    for (const bool moving : {true, false})
      found = space.for_each_boundary_vertex(moving ? p.moving : p.fixed, [&](const auto &cell, unsigned int v, unsigned int) {
        cell->get_dof_indices(cell_dofs_here);
        for (unsigned int c = 0; c < 3; ++c)
        {
          const auto dof = cell_dofs_here[3 * v + c];
          if (owned.is_element(dof) && seen.insert(PetscInt(dof)).second)
            constraints.push_back({PetscInt(dof), c, cell->vertex(v), moving,
                                   space.mesh().mesh().cells[cell->id().get_coarse_cell_id()][v]});
        }
      });
    std::vector<unsigned int> named = p.moving;
    named.insert(named.end(), p.fixed.begin(), p.fixed.end());
    for (const unsigned int id : named)
      if (dealii::Utilities::MPI::max(int(found.count(id)), space.comm()) == 0)
        throw InputError("fluid mesh: no boundary face carries the id " + std::to_string(id) +
                         " named in ALE/Moving or Fixed boundaries (common/mesh_tags.h)");
    for (const Constraint &c : constraints)
      fixed_rows.push_back(c.dof);
  }

  void MeshLifting::build_cells()
  {
    // The last step's mesh X + d_ALE^n: the increment's problem lives there.
    for (unsigned int k = 0; k < reference.size(); ++k)
    {
      std::array<Tensor<1, 3>, 4> x = reference[k];
      for (unsigned int v = 0; v < 4; ++v)
        for (unsigned int c = 0; c < 3; ++c)
          x[v][c] += gathered_base[positions[12 * k + 3 * v + c]];
      cells[k] = LiftingCell(x);
    }
  }

  void MeshLifting::begin_step(double t)
  {
    Timers::Scope scope(timers.section("ale step set-up"));
    time = t;
    wall_function.set_time(t);
    if (p.choice.incremental)
      build_cells();
    // d^n + (d^n - d^(n-1)) inside: a motion that goes on as it went needs about one
    // Newton iteration less. The last step's d_ALE if that guess inverts a cell.
    const bool extrapolate = p.extrapolate && has_previous;
    if (extrapolate)
    {
      d.sadd(2.0, -1.0, previous);
      set_boundary_values();
      if (dealii::Utilities::MPI::min(min_det_F(), space.comm()) > 0)
        return;
      d = accepted;
    }
    set_boundary_values();
  }

  void MeshLifting::set_boundary_values()
  {
    std::string bad;
    for (const Constraint &c : constraints)
    {
      const double value = !c.moving              ? 0.0
                           : received_wall.empty() ? wall_function.value(c.x, c.component)
                                                   : received_wall[3 * c.wall + c.component];
      if (!std::isfinite(value))
        bad = "ALE/Boundary displacement is not finite at " + position_text(c.x) + ", t = " + std::to_string(time) + " s";
      d(c.dof) = value;
    }
    d.compress(dealii::VectorOperation::insert);
    ghosted = d;
    space.gather(ghosted, gathered);
    if (dealii::Utilities::MPI::max(int(!bad.empty()), space.comm()))
      throw RunError("ale: " + (bad.empty() ? std::string("boundary data not finite on another rank") : bad));
  }

  double MeshLifting::assemble(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian)
  {
    // A total linear lifting's matrix, once assembled, holds for every step.
    if (constant_operator() && operator_assembled)
      jacobian = nullptr;
    operator_assembled = operator_assembled || jacobian;
    Timers::Scope scope(timers.section(jacobian ? "ale assembly (residual + Jacobian)" : "ale assembly (residual)"));
    residual = 0;
    if (!linear())
      magnitude = 0;
    CellSystem                                   s;
    std::array<double, 12>                       cell_d;
    std::vector<dealii::types::global_dof_index> indices(12);
    std::vector<double>                          R(12), R_magnitude(12);
    std::string                                  inverted;
    for (unsigned int k = 0; k < cells.size(); ++k)
    {
      // The incremental problem's unknown is the increment from the last step.
      for (unsigned int i = 0; i < 12; ++i)
        cell_d[i] = gathered[positions[12 * k + i]] - (p.choice.incremental ? gathered_base[positions[12 * k + i]] : 0.0);
      const bool ok = evaluate(cells[k], cell_d.data(), s);
      if (!ok)
      {
        // Recorded, not thrown: every rank must reach the collective end of the assembly.
        if (inverted.empty())
        {
          const Tensor<1, 3> centre = 0.25 * (reference[k][0] + reference[k][1] + reference[k][2] + reference[k][3]);
          inverted = "inverted element at " + position_text(centre) + " (reference position)";
        }
        s.R.fill(0);
        s.K.fill(0);
      }
      indices.assign(dofs.begin() + 12 * k, dofs.begin() + 12 * (k + 1));
      std::copy(s.R.begin(), s.R.end(), R.begin());
      residual.add(indices, R);
      if (!linear()) // a linear lifting's one solve has no stopping test
      {
        std::transform(R.begin(), R.end(), R_magnitude.begin(), [](double r) { return std::abs(r); });
        magnitude.add(indices, R_magnitude);
      }
      if (jacobian)
        jacobian->set_cell(k, s.K.data());
    }
    // Before finish_assembly, which throws for a rejected cell: a backtracking Newton assembles
    // again, and PETSc refuses to reset a vector with additions pending.
    if (!linear())
    {
      magnitude.compress(dealii::VectorOperation::add);
      zero_fixed_rows(magnitude);
      round_off = std::numeric_limits<double>::epsilon() * magnitude.l2_norm();
    }
    return finish_assembly(residual, jacobian, fixed_rows, true, "ale", inverted, "at t = " + std::to_string(time) + " s");
  }

  void MeshLifting::zero_fixed_rows(dealii::PETScWrappers::MPI::Vector &v) const
  {
    const std::vector<PetscScalar> zeros(fixed_rows.size(), 0.0);
    check_petsc(VecSetValues(static_cast<const Vec &>(v), PetscInt(fixed_rows.size()), fixed_rows.data(), zeros.data(), INSERT_VALUES),
                "VecSetValues");
    v.compress(dealii::VectorOperation::insert);
  }

  bool MeshLifting::evaluate(const LiftingCell &cell, const double *cell_d, CellSystem &s) const
  {
    switch (p.choice.lifting)
    {
      case LiftingChoice::Lifting::nonlinear:
        return QualityWeightedLifting::evaluate(cell, cell_d, s);
      case LiftingChoice::Lifting::harmonic:
        return harmonic.evaluate(cell, cell_d, s);
      case LiftingChoice::Lifting::linear_elastic:
        return elastic.evaluate(cell, cell_d, s);
    }
    return false;
  }

  void MeshLifting::update(const dealii::PETScWrappers::MPI::Vector &increment)
  {
    // The Krylov solve meets the identity rows of the boundary DoFs only to its (loose)
    // tolerance: their increment is zeroed so that d_ALE matches the wall exactly.
    masked = increment;
    zero_fixed_rows(masked);
    d += masked;
    ghosted = d;
    space.gather(ghosted, gathered);
  }

  double MeshLifting::min_det_F() const
  {
    double                 smallest = std::numeric_limits<double>::infinity();
    for (unsigned int k = 0; k < reference_cells.size(); ++k)
      smallest = std::min(smallest, dealii::determinant(deformation_gradient(k)));
    return smallest;
  }

  Tensor<2, 3> MeshLifting::deformation_gradient(unsigned int k) const
  {
    std::array<double, 12> cell_d;
    for (unsigned int i = 0; i < 12; ++i)
      cell_d[i] = gathered[positions[12 * k + i]];
    return reference_cells[k].deformation_gradient(cell_d.data());
  }

  void MeshLifting::accept_step()
  {
    previous     = accepted;
    has_previous = true;
    accepted         = d;
    ghosted_accepted = accepted;
    space.gather(ghosted_accepted, gathered_base);
  }

  void MeshLifting::restore_accepted()
  {
    d       = accepted;
    ghosted = d;
    space.gather(ghosted, gathered);
  }

  void MeshLifting::save(CheckpointWriter &out) const
  {
    space.save(out, "ale d^n", accepted);
    space.save(out, "ale d^n-1", previous);
    out.add("ale has d^n-1", {double(has_previous)});
  }

  void MeshLifting::restore(const CheckpointReader &in)
  {
    space.restore(in, "ale d^n", accepted);
    space.restore(in, "ale d^n-1", previous);
    has_previous     = in.get("ale has d^n-1").at(0) != 0;
    ghosted_accepted = accepted;
    space.gather(ghosted_accepted, gathered_base);
    d = accepted;
    restore_accepted();
  }

  void MeshLifting::list_vertices()
  {
    // Sorted by mesh vertex id: the order of the coupling's meshes.
    std::map<unsigned int, dealii::Point<3>> on_wall;
    for (const Constraint &c : constraints)
      if (c.moving)
        on_wall[c.vertex] = c.x;
    std::map<unsigned int, unsigned int> index;
    for (const auto &[id, x] : on_wall)
    {
      index[id] = unsigned(wall.ids.size());
      wall.ids.push_back(id);
      wall.points.push_back(x);
    }
    for (Constraint &c : constraints)
      if (c.moving)
        c.wall = index.at(c.vertex);
    // The vertices of the locally owned cells: (position, owned, where one of its cells lists its DoFs).
    std::map<unsigned int, std::tuple<dealii::Point<3>, char, unsigned int>> found;
    const TetMesh                                                           &mesh = space.mesh().mesh();
    unsigned int                                                             k    = 0;
    for (const auto &cell : space.dofs().active_cell_iterators())
      if (cell->is_locally_owned())
      {
        for (unsigned int v = 0; v < 4; ++v)
          found[mesh.cells[cell->id().get_coarse_cell_id()][v]] = {
            cell->vertex(v), char(space.owned().is_element(cell->vertex_dof_index(v, 0))), 12 * k + 3 * v};
        ++k;
      }
    for (const auto &[id, entry] : found)
    {
      local.ids.push_back(id);
      local.points.push_back(std::get<0>(entry));
      local.owned.push_back(std::get<1>(entry));
      local.positions.push_back(std::get<2>(entry));
    }
  }

  void MeshLifting::set_wall_displacement(const std::vector<double> &values)
  {
    if (values.size() != 3 * wall.ids.size())
      throw RunError("ale: " + std::to_string(values.size()) + " wall displacement values for " +
                     std::to_string(wall.ids.size()) + " wall vertices");
    received_wall = values;
  }

  std::vector<double> MeshLifting::displacement_at_local_vertices() const
  {
    std::vector<double> out;
    out.reserve(3 * local.positions.size());
    for (const unsigned int at : local.positions)
      for (unsigned int c = 0; c < 3; ++c)
        out.push_back(gathered[positions[at + c]]);
    return out;
  }

  double MeshLifting::shortest_edge() const
  {
    double shortest = std::numeric_limits<double>::max();
    for (const auto &x : reference)
      for (unsigned int a = 0; a < 4; ++a)
        for (unsigned int b = a + 1; b < 4; ++b)
          shortest = std::min(shortest, (x[a] - x[b]).norm());
    return dealii::Utilities::MPI::min(shortest, space.comm());
  }

  MeshQuality MeshLifting::quality() const
  {
    MeshQuality  m;
    double       min_det = std::numeric_limits<double>::infinity(), best = min_det, worst = 0, volume = 0, cavity = 0;
    unsigned int inverted = 0, worst_cell = 0;
    for (unsigned int k = 0; k < reference_cells.size(); ++k)
    {
      const Tensor<2, 3> F   = deformation_gradient(k);
      const double       det = dealii::determinant(F);
      const double       q   = heart::ale::quality(F, reference_cells[k]);
      min_det                = std::min(min_det, det);
      best                   = std::min(best, q);
      if (q > worst || !(det > 0))
        worst_cell = k;
      worst = std::max(worst, q);
      inverted += !(det > 0);
      volume += det * reference_cells[k].volume;
      cavity += in_cavity[k] ? det * reference_cells[k].volume : 0.0;
    }
    m.min_det_F     = dealii::Utilities::MPI::min(min_det, space.comm());
    m.best_quality  = dealii::Utilities::MPI::min(best, space.comm());
    m.worst_quality = dealii::Utilities::MPI::max(worst, space.comm());
    m.inverted      = unsigned(dealii::Utilities::MPI::sum(inverted, space.comm()));
    m.volume        = dealii::Utilities::MPI::sum(volume, space.comm());
    m.cavity_volume = dealii::Utilities::MPI::sum(cavity, space.comm());
    // The rank that holds the worst cell names it.
    const bool mine = !reference_cells.empty() && worst == m.worst_quality;
    std::string place = mine ? position_text(0.25 * (reference[worst_cell][0] + reference[worst_cell][1] +
                                             reference[worst_cell][2] + reference[worst_cell][3]))
                             : std::string();
    const int owner = dealii::Utilities::MPI::max(mine ? int(dealii::Utilities::MPI::this_mpi_process(space.comm())) : -1,
                                                  space.comm());
    place.resize(64, ' ');
    MPI_Bcast(place.data(), 64, MPI_CHAR, std::max(owner, 0), space.comm());
    m.worst_place = place.substr(0, place.find_last_not_of(' ') + 1);
    return m;
  }

  std::string MeshLifting::write(const std::string &dir, const std::string &name, unsigned int index, double t) const
  {
    Timers::Scope scope(timers.section("output"));
    return space.write(dir, name, index, t, {{&ghosted, std::vector<std::string>(3, "d_ALE")}});
  }
} // namespace heart::ale
