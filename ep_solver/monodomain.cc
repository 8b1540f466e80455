#include "monodomain.h"

#include "checkpoint.h"
#include "field_series.h"

#include "dealii_mesh.h"

#include "errors.h"

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/tria_description.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/petsc_solver.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/numerics/data_out.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace heart::ep
{
  namespace
  {
    /// Owned entries of a PETSc vector as a raw array, for the node loops.
    class LocalArray
    {
    public:
      explicit LocalArray(dealii::PETScWrappers::MPI::Vector &v)
        : vec(static_cast<const Vec &>(v))
      {
        if (VecGetArray(vec, &data) != 0 || data == nullptr)
          throw RunError("PETSc: cannot access the local part of a vector");
      }
      ~LocalArray() { VecRestoreArray(vec, &data); }
      double &operator[](std::size_t i) { return data[i]; }

    private:
      Vec          vec;
      PetscScalar *data = nullptr;
    };

  } // namespace

  double Stimulus::shape_at(const Point<3> &x) const
  {
    if (shape == Shape::gaussian)
      {
        double sum = 0;
        for (const auto &c : points)
          sum += std::exp(-x.distance_square(c) / (radius * radius));
        return sum;
      }
    const double eps = 1e-12;
    for (unsigned int d = 0; d < 3; ++d)
      if (x[d] < lower[d] - eps || x[d] > upper[d] + eps)
        return 0.0;
    return 1.0;
  }

  bool Stimulus::on(double t) const
  {
    const double since = t - start;
    if (since < 0)
      return false;
    return (period > 0 ? std::fmod(since, period) : since) < duration;
  }

  Monodomain::Monodomain(MPI_Comm comm, const MonodomainParameters &parameters, Timers &timers)
    : comm(comm)
    , parameters(parameters)
    , timers(timers)
    , ionic(make_ionic_model(parameters.ionic_model))
  {
    if (parameters.lumped_mass && parameters.degree > 1)
      throw InputError("Electrophysiology/Lumped mass = true needs P1 elements: row-sum lumping "
                       "of P2 tetrahedra gives non-positive vertex masses");
  }

  void Monodomain::create_slab(const Point<3> &lower, const Point<3> &upper, double dx)
  {
    Timers::Scope scope(timers.section("mesh"));
    std::vector<unsigned int> repetitions(3);
    for (unsigned int d = 0; d < 3; ++d)
      repetitions[d] = std::max(1u, unsigned(std::lround((upper[d] - lower[d]) / dx)));
    // Every rank builds the (small) serial box and keeps its METIS part of it.
    dealii::Triangulation<3> serial;
    dealii::GridGenerator::subdivided_hyper_rectangle_with_simplices(serial, repetitions, lower, upper);
    domain = std::make_unique<DistributedMesh>(comm, serial);
  }

  void Monodomain::create_from_mesh(const TetMesh &case_mesh, const FibreField &fibre_field)
  {
    Timers::Scope scope(timers.section("mesh"));
    fibres = fibre_field;
    domain       = std::make_unique<DistributedMesh>(comm, case_mesh);
    own_vertices = domain->local_vertices();
  }

  std::size_t Monodomain::local_index(unsigned int v) const
  {
    const auto at = std::lower_bound(own_vertices.begin(), own_vertices.end(), v);
    if (at == own_vertices.end() || *at != v)
      throw RunError("Monodomain: mesh vertex " + std::to_string(v) + " is not on this rank's cells");
    return std::size_t(at - own_vertices.begin());
  }

  const std::vector<Monodomain::FibreFrame> &Monodomain::fibre_frames(const dealii::Quadrature<3> &quadrature) const
  {
    for (const auto &[rule, frames] : frame_cache)
      if (rule == quadrature.get_points())
        return frames;
    const unsigned int      n_q = quadrature.size();
    std::vector<FibreFrame> frames(triangulation().n_active_cells() * n_q,
                                   FibreFrame{{parameters.f0, parameters.s0, parameters.n0}});
    if (!mesh().cells.empty())
      for (const auto &cell : triangulation().active_cell_iterators())
        if (cell->is_locally_owned())
          for (unsigned int q = 0; q < n_q; ++q)
            frames[cell->active_cell_index() * n_q + q] =
              fibres.at(mesh(), cell->id().get_coarse_cell_id(), quadrature.point(q));
    frame_cache.emplace_back(quadrature.get_points(), std::move(frames));
    return frame_cache.back().second;
  }

  void Monodomain::rebuild_operators()
  {
    Timers::Scope scope(timers.section("assembly and preconditioner"));
    lumped_mass   = 0;
    stimulus_load = 0;
    assemble(dt);
    // A new matrix needs a new preconditioner: the deformation changes D and J cell by cell.
    if (parameters.jacobi)
    {
      auto jacobi = std::make_unique<dealii::PETScWrappers::PreconditionJacobi>();
      jacobi->initialize(system_matrix);
      preconditioner = std::move(jacobi);
      return;
    }
    auto                                                         amg = std::make_unique<dealii::PETScWrappers::PreconditionBoomerAMG>();
    dealii::PETScWrappers::PreconditionBoomerAMG::AdditionalData amg_data;
    amg_data.symmetric_operator = true;
    amg->initialize(system_matrix, amg_data);
    preconditioner = std::move(amg);
  }

  void Monodomain::set_displacement(const std::vector<double> &d)
  {
    if (mesh().cells.empty())
      throw InputError("Electrophysiology: a displacement field needs a case mesh (Mesh = case)");
    if (d.size() != 3 * own_vertices.size())
      throw RunError("Monodomain::set_displacement: " + std::to_string(d.size() / 3) + " vertex values for " +
                     std::to_string(own_vertices.size()) + " local vertices");
    cell_F.assign(triangulation().n_active_cells(), dealii::unit_symmetric_tensor<3>());
    for (const auto &cell : triangulation().active_cell_iterators())
    {
      if (!cell->is_locally_owned())
        continue;
      // F = I + ∇d of the linear interpolant: with E = [x1-x0, x2-x0, x3-x0] and
      // D = [d1-d0, d2-d0, d3-d0] (columns), ∇d = D E^-1.
      const auto  &v = mesh().cells[cell->id().get_coarse_cell_id()];
      std::size_t  at[4];
      for (unsigned int k = 0; k < 4; ++k)
        at[k] = local_index(v[k]);
      Tensor<2, 3> E, D;
      for (unsigned int k = 0; k < 3; ++k)
        for (unsigned int i = 0; i < 3; ++i)
        {
          E[i][k] = mesh().points[v[k + 1]][i] - mesh().points[v[0]][i];
          D[i][k] = d[3 * at[k + 1] + i] - d[3 * at[0] + i];
        }
      const Tensor<2, 3> F = dealii::unit_symmetric_tensor<3>() + D * dealii::invert(E);
      if (!(dealii::determinant(F) > 0))
      {
        const Point<3> c = cell->center();
        throw RunError("the displacement inverts the cell at (" + std::to_string(c[0]) + ", " + std::to_string(c[1]) +
                       ", " + std::to_string(c[2]) + ") m: det F = " + std::to_string(dealii::determinant(F)));
      }
      cell_F[cell->active_cell_index()] = F;
    }
    vertex_displacement = d;
    if (!displacement_space)
      displacement_space = std::make_unique<SimplexSpace>(*domain, 1, 3);
    rebuild_operators();
  }

  unsigned int Monodomain::n_cells() const
  {
    return triangulation().n_global_active_cells();
  }

  void Monodomain::setup(double step, unsigned int n_sub, const Stimulus &box)
  {
    Timers::Scope scope(timers.section("setup"));
    substeps = n_sub;
    dt       = step / n_sub;
    stimulus = box;
    space = std::make_unique<SimplexSpace>(*domain, parameters.degree, 1);

    dealii::DynamicSparsityPattern dsp(relevant());
    dealii::DoFTools::make_sparsity_pattern(dof_handler(), dsp);
    dealii::SparsityTools::distribute_sparsity_pattern(dsp, owned(), comm, relevant());
    integrate_reference();
    system_matrix.reinit(owned(), owned(), dsp, comm);
    system_cells = std::make_unique<CellMatrix>(system_matrix.petsc_matrix(), reference.dofs, reference.n);
    if (!parameters.lumped_mass)
      {
        mass_matrix.reinit(owned(), owned(), dsp, comm);
        mass_cells = std::make_unique<CellMatrix>(mass_matrix.petsc_matrix(), reference.dofs, reference.n);
      }
    v.reinit(owned(), comm);
    previous_v.reinit(owned(), comm);
    rhs.reinit(owned(), comm);
    work.reinit(owned(), comm);
    lumped_mass.reinit(owned(), comm);
    stimulus_load.reinit(owned(), comm);
    rebuild_operators();
    if (stimulus_load.l1_norm() == 0)
      throw InputError("Electrophysiology/Stimulus: the stimulus reaches no point of the mesh()");

    // Nodes: the owned() degrees of freedom, in the order of the local PETSc range.
    std::map<dealii::types::global_dof_index, Point<3>> support;
    dealii::DoFTools::map_dofs_to_support_points(mapping(), dof_handler(), support);
    const std::size_t n = owned().n_elements();
    points.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      points[i] = support.at(owned().nth_index_in_set(i));

    states = std::make_unique<StateArrays>(ionic->n_states(), n);
    cell_types.assign(n, parameters.cell_type);
    v_mV.resize(n);
    I_ion.resize(n);
    ionic->initialise(n, cell_types.data(), v_mV.data(), states->data());
    // The nodal shape only tells the ionic model which ion carries the applied current.
    I_app_shape.assign(n, 0.0);
    I_stim.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      I_app_shape[i] = stimulus.shape_at(points[i]);
    {
      LocalArray vl(v);
      for (std::size_t i = 0; i < n; ++i)
        vl[i] = 1e-3 * v_mV[i];
    }
    previous_v = v;
  }

  unsigned long Monodomain::n_stimulated() const
  {
    unsigned long local = 0, total = 0;
    for (const double s : I_app_shape)
      local += s > 1e-3;
    MPI_Allreduce(&local, &total, 1, MPI_UNSIGNED_LONG, MPI_SUM, comm);
    return total;
  }

  void Monodomain::integrate_reference()
  {
    const dealii::QGaussSimplex<3> quadrature(parameters.degree + 1);
    // The stimulus shape (a box edge, a narrow Gaussian) needs more points than the matrices.
    const dealii::QGaussSimplex<3> fine(4);
    dealii::FEValues<3>            values(mapping(), fe(), quadrature,
                               dealii::update_values | dealii::update_gradients | dealii::update_JxW_values);
    dealii::FEValues<3>            load_values(mapping(), fe(), fine,
                                    dealii::update_values | dealii::update_quadrature_points |
                                      dealii::update_JxW_values);
    const unsigned int             n = fe().n_dofs_per_cell(), n_q = quadrature.size();
    const std::vector<FibreFrame> &frames = fibre_frames(quadrature);
    reference = ReferenceIntegrals{n, n_q, {}, {}, {}, {}, {}};
    std::vector<dealii::types::global_dof_index> indices(n);
    for (const auto &cell : dof_handler().active_cell_iterators())
      if (cell->is_locally_owned())
        {
          values.reinit(cell);
          cell->get_dof_indices(indices);
          reference.dofs.insert(reference.dofs.end(), indices.begin(), indices.end());
          for (unsigned int i = 0; i < n; ++i)
            for (unsigned int j = 0; j < n; ++j)
              {
                double m = 0;
                for (unsigned int q = 0; q < n_q; ++q)
                  m += values.shape_value(i, q) * values.shape_value(j, q) * values.JxW(q);
                reference.mass.push_back(m);
              }
          const FibreFrame *frame = &frames[cell->active_cell_index() * n_q];
          for (unsigned int q = 0; q < n_q; ++q)
            {
              reference.weights.push_back(values.JxW(q));
              for (const Tensor<1, 3> &a : frame[q])
                for (unsigned int j = 0; j < n; ++j)
                  reference.derivatives.push_back(values.shape_grad(j, q) * a);
            }
          load_values.reinit(cell);
          double *b = &*reference.load.insert(reference.load.end(), n, 0.0);
          for (unsigned int q = 0; q < fine.size(); ++q)
            if (const double shape = stimulus.shape_at(load_values.quadrature_point(q)); shape > 0)
              for (unsigned int i = 0; i < n; ++i)
                b[i] += shape * load_values.shape_value(i, q) * load_values.JxW(q);
        }
  }

  void Monodomain::assemble(double step)
  {
    // Geometric feedback: every term is integrated over the reference configuration, the
    // mass-type ones weighted by J = det F; F is uniform (a prescribed deformation) or per cell
    // (from a displacement field). The pulled-back diffusion tensor is a sum over the reference
    // fibre frame (reference_direction_weights), so the cell's stiffness is a sum of the outer
    // products of the stored derivatives along a_i, weighted per point and direction.
    if (!(dealii::determinant(parameters.F) > 0))
      throw InputError("Electrophysiology/Deformation gradient: det F = " + std::to_string(dealii::determinant(parameters.F)) +
                       " is not positive (an inverted configuration)");
    const unsigned int             n = reference.n, n_q = reference.n_q;
    const std::vector<FibreFrame> &frames = fibre_frames(dealii::QGaussSimplex<3>(parameters.degree + 1));
    const double                   a      = parameters.chi * parameters.Cm / step;
    std::vector<double>            cell_A(n * n), cell_M(n * n), cell_b(n);
    std::size_t                    k = 0;
    for (const auto &cell : dof_handler().active_cell_iterators())
      if (cell->is_locally_owned())
        {
          const Tensor<2, 3> &F     = deformation(cell);
          const double        J     = dealii::determinant(F);
          const FibreFrame   *frame = &frames[cell->active_cell_index() * n_q];
          const double       *g     = &reference.derivatives[k * n_q * 3 * n];
          std::fill(cell_A.begin(), cell_A.end(), 0.0);
          // The upper triangle, mirrored below (the matrices are symmetric).
          for (unsigned int q = 0; q < n_q; ++q)
            {
              const auto &[f0, s0, n0] = frame[q];
              const auto  directions   = reference_direction_weights(parameters.sigma, F, f0, s0, n0);
              for (unsigned int d = 0; d < 3; ++d, g += n)
                {
                  const double w = directions[d] * reference.weights[k * n_q + q];
                  for (unsigned int i = 0; i < n; ++i)
                    {
                      const double wg = w * g[i];
                      for (unsigned int j = i; j < n; ++j)
                        cell_A[i * n + j] += wg * g[j];
                    }
                }
            }
          for (unsigned int i = 0; i < n; ++i)
            for (unsigned int j = 0; j < i; ++j)
              cell_A[i * n + j] = cell_A[j * n + i];
          const double *M = &reference.mass[k * n * n];
          const auto   *dofs = &reference.dofs[k * n];
          if (parameters.lumped_mass)
            {
              for (unsigned int i = 0; i < n; ++i)
                {
                  cell_b[i] = J * std::accumulate(M + i * n, M + (i + 1) * n, 0.0);
                  cell_A[i * n + i] += a * cell_b[i];
                }
              lumped_mass.add(n, dofs, cell_b.data());
            }
          else
            {
              for (unsigned int e = 0; e < n * n; ++e)
                {
                  cell_M[e] = J * M[e];
                  cell_A[e] += a * cell_M[e];
                }
              mass_cells->set_cell(k, cell_M.data());
            }
          system_cells->set_cell(k, cell_A.data());
          for (unsigned int i = 0; i < n; ++i)
            cell_b[i] = J * reference.load[k * n + i];
          stimulus_load.add(n, dofs, cell_b.data());
          ++k;
        }
    system_cells->sum_cells();
    if (mass_cells)
      mass_cells->sum_cells();
    lumped_mass.compress(dealii::VectorOperation::add);
    stimulus_load.compress(dealii::VectorOperation::add);
  }

  void Monodomain::set_uniform_state(double V, const std::vector<double> &state)
  {
    if (state.size() != ionic->n_states())
      throw RunError("Monodomain::set_uniform_state: " + std::to_string(state.size()) + " states for a model of " +
                     std::to_string(ionic->n_states()));
    const std::size_t n = v_mV.size();
    for (std::size_t i = 0; i < n; ++i)
    {
      v_mV[i] = V;
      for (unsigned int k = 0; k < state.size(); ++k)
        (*states)[k][i] = state[k];
    }
    {
      LocalArray vl(v);
      for (std::size_t i = 0; i < n; ++i)
        vl[i] = 1e-3 * V;
    }
    previous_v = v;
  }

  std::vector<double> Monodomain::calcium() const
  {
    const double *ca = (*states)[ionic->calcium_index()];
    return std::vector<double>(ca, ca + v_mV.size());
  }

  void Monodomain::substep(double t)
  {
    const std::size_t n      = v_mV.size();
    const double      chi_Cm = parameters.chi * parameters.Cm;
    // Mid-substep, so that a pulse of duration T is on for round(T / dt) substeps whatever
    // the rounding of t (the paper evaluates I_app at the end of the substep).
    const double I_app = stimulus.on(t + 0.5 * dt) ? stimulus.amplitude : 0.0;
    {
      // The applied current per capacitance, in the cell model's sign convention (negative
      // depolarises): TTP06 lets it carry K+.
      Timers::Scope scope(timers.section("ionic model"));
      for (std::size_t i = 0; i < n; ++i)
        I_stim[i] = -I_app * I_app_shape[i] / chi_Cm;
      ionic->step(n, 1e3 * dt, v_mV.data(), cell_types.data(), I_app > 0 ? I_stim.data() : nullptr,
                  states->data(), I_ion.data());
    }
    {
      // rhs = M [(chi Cm/dt) v^n - chi Cm I_ion] + I_app b. I_ion [mV/ms] = [V/s].
      Timers::Scope scope(timers.section("right-hand side"));
      {
        LocalArray w(work), vl(v);
        for (std::size_t i = 0; i < n; ++i)
          w[i] = chi_Cm / dt * vl[i] - chi_Cm * I_ion[i];
      }
      if (parameters.lumped_mass)
        {
          rhs = work;
          rhs.scale(lumped_mass);
        }
      else
        mass_matrix.vmult(rhs, work);
      if (I_app > 0)
        rhs.add(I_app, stimulus_load);
    }
    {
      Timers::Scope                        scope(timers.section("linear solve (CG)"));
      // CG starts from the linear extrapolation 2 v^n - v^{n-1}: away from the fronts v^{n+1}
      // is that to O(dt^2), and the initial residual is smaller than from v^n.
      work = v;
      v.sadd(2.0, -1.0, previous_v);
      previous_v = work;
      dealii::SolverControl                control(1000, parameters.solver_tolerance * rhs.l2_norm());
      dealii::PETScWrappers::SolverCG      cg(control, comm);
      try
        {
          cg.solve(system_matrix, v, rhs, *preconditioner);
        }
      catch (const std::exception &e)
        {
          throw RunError("monodomain CG did not converge at t = " + std::to_string(t) +
                         " s: " + e.what());
        }
      iterations = control.last_step();
      all_iterations += iterations;
      ++solves;
    }
    gather_potential();
  }

  void Monodomain::save(CheckpointWriter &out) const
  {
    // The potentials v^n and v^{n-1} in V as the solver holds them (v_mV follows from v^n).
    const std::size_t   n = v_mV.size(), components = 2 + ionic->n_states();
    std::vector<double> values(n * components);
    for (std::size_t i = 0; i < n; ++i)
    {
      values[i * components]     = v(owned().nth_index_in_set(i));
      values[i * components + 1] = previous_v(owned().nth_index_in_set(i));
      for (unsigned int k = 0; k < ionic->n_states(); ++k)
        values[i * components + 2 + k] = (*states)[k][i];
    }
    out.add_field("monodomain potentials and ionic states", node_ids(), values, unsigned(components));
  }

  void Monodomain::restore(const CheckpointReader &in)
  {
    const std::size_t         n = v_mV.size(), components = 2 + ionic->n_states();
    const std::vector<double> values =
      in.get_field("monodomain potentials and ionic states", node_ids(), unsigned(components));
    {
      LocalArray vl(v), previous(previous_v);
      for (std::size_t i = 0; i < n; ++i)
      {
        vl[i]       = values[i * components];
        previous[i] = values[i * components + 1];
        for (unsigned int k = 0; k < ionic->n_states(); ++k)
          (*states)[k][i] = values[i * components + 2 + k];
      }
    }
    gather_potential();
  }

  void Monodomain::gather_potential()
  {
    LocalArray vl(v);
    for (std::size_t i = 0; i < v_mV.size(); ++i)
      {
        v_mV[i] = 1e3 * vl[i];
        if (!std::isfinite(v_mV[i]))
          throw RunError("the transmembrane potential is not finite at node (" +
                         std::to_string(points[i][0]) + ", " + std::to_string(points[i][1]) + ", " +
                         std::to_string(points[i][2]) + ") m");
      }
  }

  void Monodomain::ghosted(const std::vector<double> &field, dealii::PETScWrappers::MPI::Vector &out,
                           bool for_output) const
  {
    dealii::PETScWrappers::MPI::Vector owned_values(owned(), comm);
    for (std::size_t i = 0; i < field.size(); ++i)
      owned_values(owned().nth_index_in_set(i)) = !for_output || std::isfinite(field[i]) ? field[i] : -1.0;
    owned_values.compress(dealii::VectorOperation::insert);
    out.reinit(owned(), relevant(), comm);
    out = owned_values;
  }

  std::vector<double> Monodomain::evaluate(const std::vector<double>   &field,
                                           const std::vector<Point<3>> &at) const
  {
    dealii::PETScWrappers::MPI::Vector values;
    ghosted(field, values, false);
    const std::vector<LocatedPoint> located = locate_points(dof_handler(), mapping(), at);
    std::vector<double>             result(at.size(), 0.0);
    for (std::size_t k = 0; k < at.size(); ++k)
      if (located[k].mine)
        for (unsigned int i = 0; i < fe().n_dofs_per_cell(); ++i)
          {
            // Skip vanishing weights: an unreached (infinite) node must not turn a point
            // at or next to an activated node into NaN.
            const double N = fe().shape_value(i, located[k].unit);
            if (std::abs(N) > 1e-12)
              result[k] += values(located[k].dofs[i]) * N;
          }
    MPI_Allreduce(MPI_IN_PLACE, result.data(), int(result.size()), MPI_DOUBLE, MPI_SUM, comm);
    return result;
  }

  void Monodomain::displacement_vector(dealii::PETScWrappers::MPI::Vector &out) const
  {
    const dealii::IndexSet &mine = displacement_space->owned();
    dealii::PETScWrappers::MPI::Vector values(mine, comm);
    for (const auto &cell : displacement_space->dofs().active_cell_iterators())
      if (cell->is_locally_owned())
        for (unsigned int v = 0; v < 4; ++v)
          for (unsigned int c = 0; c < 3; ++c)
            if (const auto dof = cell->vertex_dof_index(v, c); mine.is_element(dof))
              values(dof) = vertex_displacement[3 * local_index(mesh().cells[cell->id().get_coarse_cell_id()][v]) + c];
    values.compress(dealii::VectorOperation::insert);
    out.reinit(mine, displacement_space->relevant(), comm);
    out = values;
  }

  std::string Monodomain::write(const std::string &dir, const std::string &name, unsigned int index,
                                double time,
                                const std::vector<std::pair<std::string, const std::vector<double> *>> &fields) const
  {
    Timers::Scope                                   scope(timers.section("output"));
    std::vector<dealii::PETScWrappers::MPI::Vector> with_ghosts(fields.size());
    dealii::DataOut<3>                              out;
    out.attach_dof_handler(dof_handler());
    for (std::size_t k = 0; k < fields.size(); ++k)
      {
        ghosted(*fields[k].second, with_ghosts[k], true);
        out.add_data_vector(with_ghosts[k], fields[k].first);
      }
    dealii::PETScWrappers::MPI::Vector displacement;
    if (!vertex_displacement.empty())
      {
        displacement_vector(displacement);
        out.add_data_vector(displacement_space->dofs(), displacement, std::vector<std::string>(3, "displacement_m"),
                            std::vector<dealii::DataComponentInterpretation::DataComponentInterpretation>(
                              3, dealii::DataComponentInterpretation::component_is_part_of_vector));
      }
    out.build_patches(mapping());
    // Fast compression: output is a large share of a small run's time (docs/ep.md).
    out.set_flags(dealii::DataOutBase::VtkFlags(time, index, true,
                                                dealii::DataOutBase::VtkFlags::best_speed));
    return write_pvtu(out, dir, name, index, comm);
  }
} // namespace heart::ep
