#include "implicit_coupling.h"

#include <Eigen/Dense>

#include <cmath>
#include <stdexcept>
#include <string>

namespace heart::coupling
{
  namespace
  {
    constexpr double converged_flag = 1.0, continue_flag = 0.0, failed_flag = -1.0;
  }

  Acceleration ImplicitSettings::parse_acceleration(const std::string &name)
  {
    if (name == "constant")
      return Acceleration::constant;
    if (name == "aitken")
      return Acceleration::aitken;
    if (name == "iqn-ils")
      return Acceleration::iqn_ils;
    throw std::invalid_argument("unknown acceleration '" + name + "' (constant, aitken, iqn-ils)");
  }

  FixedPointAccelerator::FixedPointAccelerator(const ImplicitSettings &settings, MPI_Comm comm)
    : settings(settings)
    , comm(comm)
  {}

  void FixedPointAccelerator::start_step()
  {
    omega = settings.omega;
    previous_r.clear();
    previous_gx.clear();
    if (settings.reuse_steps > 0 && !dr.empty())
      {
        earlier.emplace_front(std::move(dr), std::move(dgx));
        if (earlier.size() > settings.reuse_steps)
          earlier.pop_back();
      }
    dr.clear();
    dgx.clear();
  }

  std::vector<double> FixedPointAccelerator::history() const
  {
    // [blocks, then per block: columns m, length n, the m dr columns, the m dgx columns]; the
    // current step's columns first, as start_step() would file them.
    std::vector<double> flat = {0};
    const auto          add  = [&](const std::vector<std::vector<double>> &r, const std::vector<std::vector<double>> &g) {
      flat[0] += 1;
      flat.push_back(double(r.size()));
      flat.push_back(r.empty() ? 0.0 : double(r[0].size()));
      for (const auto *columns : {&r, &g})
        for (const auto &column : *columns)
          flat.insert(flat.end(), column.begin(), column.end());
    };
    if (settings.reuse_steps > 0)
      {
        add(dr, dgx);
        for (const auto &[r, g] : earlier)
          add(r, g);
      }
    return flat;
  }

  void FixedPointAccelerator::restore_history(const std::vector<double> &flat)
  {
    std::size_t k      = 1;
    const auto  take   = [&](std::size_t m, std::size_t n) {
      std::vector<std::vector<double>> columns(m, std::vector<double>(n));
      for (auto &column : columns)
        for (double &value : column)
          value = flat.at(k++);
      return columns;
    };
    earlier.clear();
    const std::size_t blocks = flat.empty() ? 0 : std::size_t(flat[0]);
    for (std::size_t b = 0; b < blocks; ++b)
      {
        const std::size_t m = std::size_t(flat.at(k)), n = std::size_t(flat.at(k + 1));
        k += 2;
        auto r = take(m, n), g = take(m, n);
        if (b == 0)
          dr = std::move(r), dgx = std::move(g);
        else
          earlier.emplace_back(std::move(r), std::move(g));
      }
    if (k != flat.size())
      throw std::invalid_argument("FixedPointAccelerator::restore_history: " + std::to_string(flat.size()) +
                                  " values, the blocks take " + std::to_string(k));
  }

  double FixedPointAccelerator::dot(const std::vector<double> &a, const std::vector<double> &b) const
  {
    double local = 0, global = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      local += a[i] * b[i];
    MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_SUM, comm);
    return global;
  }

  std::size_t FixedPointAccelerator::global_size(std::size_t local) const
  {
    unsigned long mine = local, total = 0;
    MPI_Allreduce(&mine, &total, 1, MPI_UNSIGNED_LONG, MPI_SUM, comm);
    return std::size_t(total);
  }

  bool FixedPointAccelerator::converged(const std::vector<double> &x, const std::vector<double> &gx)
  {
    std::vector<double> r(x.size());
    for (std::size_t i = 0; i < x.size(); ++i)
      r[i] = gx[i] - x[i];
    last_norm = std::sqrt(dot(r, r));
    return last_norm <= settings.absolute_tolerance + settings.relative_tolerance * std::sqrt(dot(gx, gx));
  }

  std::vector<double> FixedPointAccelerator::next(const std::vector<double> &x,
                                                  const std::vector<double> &gx)
  {
    const std::size_t   n = x.size();
    std::vector<double> r(n), out(n);
    for (std::size_t i = 0; i < n; ++i)
      r[i] = gx[i] - x[i];

    if (settings.acceleration == Acceleration::iqn_ils && (!previous_r.empty() || !earlier.empty()))
      {
        if (!previous_r.empty())
          {
            std::vector<double> a(n), b(n);
            for (std::size_t i = 0; i < n; ++i)
              {
                a[i] = r[i] - previous_r[i];
                b[i] = gx[i] - previous_gx[i];
              }
            dr.insert(dr.begin(), a);
            dgx.insert(dgx.begin(), b);
          }
        // The earlier steps' columns make the first update of a step; from the second on, the
        // step's own differences describe the current Jacobian better than older ones (on the
        // cavity pressure, mixing them cost iterations while the elastance changes fast).
        std::vector<std::vector<double>> first_V, first_W;
        if (dr.empty())
          for (const auto &[old_dr, old_dgx] : earlier)
            {
              first_V.insert(first_V.end(), old_dr.begin(), old_dr.end());
              first_W.insert(first_W.end(), old_dgx.begin(), old_dgx.end());
            }
        // More columns than unknowns are linearly dependent, and on a residual that is linear
        // only piecewise the least squares then mixes the newest secant with older ones (the
        // cavity's one pressure while a valve closes: the iterates crept on at a rate of 0.92 and
        // stopped at 50 iterations). The newest columns are kept, as many as there are unknowns.
        const std::size_t unknowns = global_size(n);
        if (dr.size() > unknowns)
          dr.resize(unknowns), dgx.resize(unknowns);
        if (first_V.size() > unknowns)
          first_V.resize(unknowns), first_W.resize(unknowns);
        const auto &V = dr.empty() ? first_V : dr;
        const auto &W = dr.empty() ? first_W : dgx;
        // min |V alpha + r| through the (small) normal equations, with global products.
        const std::size_t m = V.size();
        Eigen::MatrixXd   VtV(m, m);
        Eigen::VectorXd   Vtr(m);
        for (std::size_t i = 0; i < m; ++i)
          {
            Vtr(i) = dot(V[i], r);
            for (std::size_t j = 0; j < m; ++j)
              VtV(i, j) = dot(V[i], V[j]);
          }
        const Eigen::VectorXd alpha = VtV.completeOrthogonalDecomposition().solve(-Vtr);
        for (std::size_t i = 0; i < n; ++i)
          {
            out[i] = gx[i];
            for (std::size_t j = 0; j < m; ++j)
              out[i] += W[j][i] * alpha(j);
          }
      }
    else
      {
        if (settings.acceleration == Acceleration::aitken && !previous_r.empty())
          {
            std::vector<double> d(n);
            for (std::size_t i = 0; i < n; ++i)
              d[i] = r[i] - previous_r[i];
            const double dd = dot(d, d);
            if (dd > 0)
              omega = -omega * dot(previous_r, d) / dd;
          }
        for (std::size_t i = 0; i < n; ++i)
          out[i] = x[i] + omega * r[i];
      }
    previous_r  = r;
    previous_gx = gx;
    return out;
  }

  ImplicitCoupling::ImplicitCoupling(Coupling &coupling, const std::string &control_channel,
                                     const ImplicitSettings &settings, bool distributed)
    : coupling(coupling)
    , control(control_channel)
    , settings(settings)
    , accelerator(settings, distributed ? coupling.communicator() : MPI_COMM_SELF)
  {}

  unsigned int
  ImplicitCoupling::drive(long step, std::vector<double> &x,
                          const std::function<std::vector<double>(const std::vector<double> &, int)> &G,
                          const Hooks &hooks)
  {
    accelerator.start_step();
    hooks.save();
    for (unsigned int k = 0; k < settings.max_iterations; ++k)
      {
        if (k > 0)
          hooks.restore();
        const std::vector<double> gx   = G(x, int(k));
        const bool                done = accelerator.converged(x, gx);
        const bool last = k + 1 == settings.max_iterations;
        coupling.send(control, step, int(k),
                      {done ? converged_flag : (last ? failed_flag : continue_flag)});
        if (done) // x stays the iterate both sides computed with
          return k + 1;
        if (!last)
          x = accelerator.next(x, gx);
      }
    throw CouplingError(exit_run_failure,
                        "implicit coupling did not converge in " + std::to_string(settings.max_iterations) +
                          " iterations at step " + std::to_string(step) + ": residual " +
                          std::to_string(accelerator.residual_norm()));
  }

  unsigned int ImplicitCoupling::follow(long step, const std::function<void(int)> &respond,
                                        const Hooks &hooks)
  {
    hooks.save();
    std::vector<double> flag;
    for (unsigned int k = 0;; ++k)
      {
        if (k > 0)
          hooks.restore();
        respond(int(k));
        coupling.receive(control, step, int(k), flag);
        if (flag[0] == converged_flag)
          return k + 1;
        if (flag[0] == failed_flag)
          throw CouplingError(exit_run_failure, "implicit coupling: the driver gave up at step " +
                                                  std::to_string(step) + " after " +
                                                  std::to_string(k + 1) + " iterations");
      }
  }
} // namespace heart::coupling
