#include "vms_les_element.h"

#include <algorithm>
#include <cmath>

namespace heart::mechanics
{
  namespace
  {
    using Vec3 = std::array<double, 3>;
    using Mat3 = std::array<Vec3, 3>;

    double dot(const Vec3 &a, const Vec3 &b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

    /// The barycentric gradients ∇λ_a of a tetrahedron and its signed volume.
    double barycentric_gradients(const VmsLesElement::Vertices &x, std::array<Vec3, 4> &g)
    {
      // J = [x1 - x0, x2 - x0, x3 - x0]; the rows of J^-1 are ∇λ_1..3, and ∇λ_0 = -Σ ∇λ_k.
      Mat3 J;
      for (unsigned int r = 0; r < 3; ++r)
        for (unsigned int k = 0; k < 3; ++k)
          J[r][k] = x[k + 1][r] - x[0][r];
      const double det = J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) -
                         J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
                         J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
      if (!(det > 0))
        return det / 6;
      // Cofactors of J, transposed, over det: (J^-1)[k][r].
      const Mat3 inverse = {{{(J[1][1] * J[2][2] - J[1][2] * J[2][1]) / det, (J[0][2] * J[2][1] - J[0][1] * J[2][2]) / det,
                              (J[0][1] * J[1][2] - J[0][2] * J[1][1]) / det},
                             {(J[1][2] * J[2][0] - J[1][0] * J[2][2]) / det, (J[0][0] * J[2][2] - J[0][2] * J[2][0]) / det,
                              (J[0][2] * J[1][0] - J[0][0] * J[1][2]) / det},
                             {(J[1][0] * J[2][1] - J[1][1] * J[2][0]) / det, (J[0][1] * J[2][0] - J[0][0] * J[2][1]) / det,
                              (J[0][0] * J[1][1] - J[0][1] * J[1][0]) / det}}};
      g[0] = {0, 0, 0};
      for (unsigned int k = 0; k < 3; ++k)
        for (unsigned int r = 0; r < 3; ++r)
        {
          g[k + 1][r] = inverse[k][r];
          g[0][r] -= inverse[k][r];
        }
      return det / 6;
    }

    constexpr double qa = 0.5854101966249685, qb = 0.1381966011250105;

    /// The velocity of a DoF vector at a point with shape values N.
    Vec3 velocity(const VmsLesElement::Vector &U, const double *N)
    {
      Vec3 u{0, 0, 0};
      for (unsigned int a = 0; a < 4; ++a)
        for (unsigned int c = 0; c < 3; ++c)
          u[c] += N[a] * U[4 * a + c];
      return u;
    }
  } // namespace

  // The 4-point rule of degree 2 on the tetrahedron (Keast 1986): every term is at most
  // quadratic in x on a P1 element once τ is fixed.
  const double VmsLesElement::quadrature[4][4] = {{qa, qb, qb, qb}, {qb, qa, qb, qb}, {qb, qb, qa, qb}, {qb, qb, qb, qa}};

  double VmsLesElement::volume(const Vertices &x)
  {
    std::array<Vec3, 4> unused;
    return barycentric_gradients(x, unused);
  }

  std::array<std::array<double, 3>, 3> VmsLesElement::metric(const std::array<std::array<double, 3>, 4> &g)
  {
    Mat3 G{};
    for (unsigned int a = 0; a < 4; ++a)
      for (unsigned int i = 0; i < 3; ++i)
        for (unsigned int j = 0; j < 3; ++j)
          G[i][j] += 0.75 * g[a][i] * g[a][j];
    return G;
  }

  VmsLesElement::Tau VmsLesElement::stabilisation(const std::array<std::array<double, 3>, 3> &G,
                                                  const std::array<double, 3> &a, double resistance) const
  {
    const double nu = p.viscosity / p.density;
    double       aGa = 0, GG = 0, trace = 0;
    for (unsigned int i = 0; i < 3; ++i)
    {
      trace += G[i][i];
      for (unsigned int j = 0; j < 3; ++j)
      {
        aGa += a[i] * G[i][j] * a[j];
        GG += G[i][j] * G[i][j];
      }
    }
    Tau t;
    const double reaction = resistance / p.density;
    t.momentum   = 1 / std::sqrt(4 / (p.dt * p.dt) + aGa + p.c_inverse * nu * nu * GG + reaction * reaction);
    t.continuity = p.grad_div_scale / (t.momentum * trace);
    return t;
  }

  void VmsLesElement::add_constant_terms(const std::array<std::array<double, 3>, 4> &g, double volume,
                                         Matrix &K) const
  {
    // μ (∇δu + ∇δuᵀ):∇(N_b e_c), -∫ δp ∂_c N_b and ∫ N_b ∇·δu: constant gradients, ∫ N = V/4.
    for (unsigned int b = 0; b < 4; ++b)
      for (unsigned int e = 0; e < 4; ++e)
      {
        const double ggb = dot(g[e], g[b]);
        for (unsigned int c = 0; c < 3; ++c)
        {
          for (unsigned int d = 0; d < 3; ++d)
            K[4 * b + c][4 * e + d] +=
              volume * p.viscosity * ((c == d ? ggb : 0.0) + (p.symmetric_stress ? g[e][c] * g[b][d] : 0.0));
          K[4 * b + c][4 * e + 3] -= volume / 4 * g[b][c];
          K[4 * b + 3][4 * e + c] += volume / 4 * g[e][c];
        }
      }
  }

  double VmsLesElement::evaluate(const Vertices &x, const State &s, Vector &R, Matrix *K,
                                 const std::array<Tau, 4> *tau_in, std::array<Tau, 4> *tau_out) const
  {
    std::array<Vec3, 4> g;
    const double        volume = barycentric_gradients(x, g);
    if (!(volume > 0))
      return volume;
    R.fill(0);
    if (K)
      for (auto &row : *K)
        row.fill(0);
    const Mat3   G   = metric(g);
    const double rho = p.density, mu = p.viscosity, dt = p.dt, dx = volume / 4, sigma = s.resistance;
    const Vector &W  = p.newton ? s.u : s.w;

    // Gradients are constant on the element: ∇u[i][j] = ∂u_i/∂x_j, ∇p; the same of (w, p_w).
    Mat3 grad_u{}, grad_w{};
    Vec3 grad_p{0, 0, 0}, grad_pw{0, 0, 0};
    for (unsigned int a = 0; a < 4; ++a)
      for (unsigned int j = 0; j < 3; ++j)
      {
        for (unsigned int i = 0; i < 3; ++i)
        {
          grad_u[i][j] += s.u[4 * a + i] * g[a][j];
          grad_w[i][j] += W[4 * a + i] * g[a][j];
        }
        grad_p[j] += s.u[4 * a + 3] * g[a][j];
        grad_pw[j] += W[4 * a + 3] * g[a][j];
      }
    const double div_u = grad_u[0][0] + grad_u[1][1] + grad_u[2][2];

    for (unsigned int q = 0; q < 4; ++q)
    {
      const double *N  = quadrature[q];
      const Vec3    u  = velocity(s.u, N), un = velocity(s.u_old, N), w = velocity(W, N), ua = velocity(s.u_ale, N);
      double        pressure = 0;
      for (unsigned int a = 0; a < 4; ++a)
        pressure += N[a] * s.u[4 * a + 3];
      Vec3 a, r, rw, advection; // advecting velocity, r_M of the unknown and of the advecting state, (a·∇)u
      for (unsigned int c = 0; c < 3; ++c)
        a[c] = w[c] - ua[c];
      for (unsigned int c = 0; c < 3; ++c)
      {
        advection[c] = dot(grad_u[c], a);
        r[c]  = rho * (u[c] - un[c]) / dt + rho * advection[c] + grad_p[c] + sigma * (u[c] - ua[c]) - s.resistive_forcing[c];
        rw[c] = rho * (w[c] - un[c]) / dt + rho * dot(grad_w[c], a) + grad_pw[c] + sigma * (w[c] - ua[c]) -
                s.resistive_forcing[c];
      }
      const Tau t = tau_in ? (*tau_in)[q] : stabilisation(G, a, sigma);
      if (tau_out)
        (*tau_out)[q] = t;
      const double tm = t.momentum, tc = t.continuity, reynolds = tm * tm / rho;

      // Residual. Momentum, test N_b e_c: Galerkin (inertia, advection, viscous, pressure),
      // SUPG τ (a·∇N_b) r_c, the VMS cross term -τ N_b ((r_w·∇)u)_c, the Reynolds stress
      // -(τ²/ρ) (r_w·∇N_b) r_c and the grad-div term ρ τ_C ∂_c N_b ∇·u. Continuity, test
      // N_b: N_b ∇·u and PSPG (τ/ρ) ∇N_b·r.
      for (unsigned int b = 0; b < 4; ++b)
      {
        const Vec3  &gb  = g[b];
        const double agb = dot(a, gb), rwgb = dot(rw, gb);
        for (unsigned int c = 0; c < 3; ++c)
        {
          double viscous = 0;
          for (unsigned int j = 0; j < 3; ++j)
            viscous += (grad_u[c][j] + (p.symmetric_stress ? grad_u[j][c] : 0.0)) * gb[j];
          R[4 * b + c] += dx * (N[b] * rho * ((u[c] - un[c]) / dt + advection[c]) + mu * viscous - gb[c] * pressure +
                                tm * agb * r[c] - tm * N[b] * dot(grad_u[c], rw) - reynolds * rwgb * r[c] +
                                rho * tc * gb[c] * div_u);
        }
        R[4 * b + 3] += dx * (N[b] * div_u + tm / rho * dot(gb, r));
      }
      if (!K)
        continue;
      // Jacobian: the derivative of each term above with respect to U_(4e+d), τ fixed. The
      // viscous and pressure–divergence terms do not depend on the point: added once below.
      auto  &row = *K;
      double agb[4], rwgb[4];
      for (unsigned int b = 0; b < 4; ++b)
      {
        agb[b]  = dot(a, g[b]);
        rwgb[b] = dot(rw, g[b]);
      }
      if (!p.newton)
      {
        add_semi_implicit_point(N, g, agb, rwgb, t, dx, sigma, row);
        continue;
      }
      for (unsigned int e = 0; e < 4; ++e)
      {
        const Vec3 &ge = g[e];
        for (unsigned int d = 0; d < 4; ++d)
        {
          const unsigned int k = 4 * e + d;
          // δu = N_e e_d (d < 3) or δp = N_e (d = 3); δa = δw = δu with Newton.
          Vec3         dr{0, 0, 0};
          const double da = d < 3 && p.newton ? N[e] : 0.0; // the one component d of δa
          if (d < 3)
            for (unsigned int c = 0; c < 3; ++c)
              dr[c] = rho * grad_u[c][d] * da + (c == d ? rho * (N[e] / dt + agb[e]) + sigma * N[e] : 0.0);
          else
            dr = ge;
          // δr_w is δr with Newton and 0 semi-implicitly.
          const Vec3 zero{0, 0, 0}, &drw = p.newton ? dr : zero;
          Vec3       grad_u_drw;
          for (unsigned int c = 0; c < 3; ++c)
            grad_u_drw[c] = tm * dot(grad_u[c], drw);
          for (unsigned int b = 0; b < 4; ++b)
          {
            const Vec3  &gb    = g[b];
            const double dagb  = d < 3 ? da * gb[d] : 0.0, drwgb = dot(drw, gb);
            const double Nb    = N[b];
            for (unsigned int c = 0; c < 3; ++c)
            {
              double value = tm * (dagb * r[c] + agb[b] * dr[c]) - Nb * grad_u_drw[c] -
                             reynolds * (drwgb * r[c] + rwgb[b] * dr[c]);
              if (d < 3)
              {
                // ρ N_b (δu/Δt + (a·∇)δu + (δa·∇)u), -τ N_b ((r_w·∇)δu)_c, ρ τ_C ∂_c N_b ∇·δu
                value += Nb * rho * grad_u[c][d] * da + rho * tc * gb[c] * ge[d];
                if (c == d)
                  value += Nb * (rho * (N[e] / dt + agb[e]) - tm * rwgb[e]);
              }
              row[4 * b + c][k] += dx * value;
            }
            row[4 * b + 3][k] += dx * tm / rho * dot(gb, dr);
          }
        }
      }
    }
    if (K)
      add_constant_terms(g, volume, *K);
    return volume;
  }

  void VmsLesElement::add_semi_implicit_point(const double *N, const std::array<std::array<double, 3>, 4> &g,
                                              const double *agb, const double *rwgb, const Tau &t, double dx,
                                              double resistance, Matrix &K) const
  {
    // The Newton terms with δa = δr_w = 0: a velocity column (e, d) has δr = m_e e_d with
    // m_e = ρ (N_e/Δt + a·∇N_e) + σ N_e (the Galerkin part has no σ: the caller adds it), a
    // pressure column δr = ∇N_e. The velocity block is then one
    // scalar per node pair on the diagonal of its components, plus grad-div; computing that
    // scalar once instead of per component pair is what makes this path cheap.
    const double rho = p.density, tm = t.momentum, reynolds = tm * tm / rho;
    for (unsigned int b = 0; b < 4; ++b)
    {
      const Vec3  &gb     = g[b];
      const double stream = tm * agb[b] - reynolds * rwgb[b]; // the SUPG and Reynolds-stress weight
      for (unsigned int e = 0; e < 4; ++e)
      {
        const Vec3  &ge = g[e];
        const double m  = rho * (N[e] / p.dt + agb[e]), mr = m + resistance * N[e];
        const double diagonal = dx * (stream * mr + N[b] * (m - tm * rwgb[e]));
        const double graddiv  = dx * rho * t.continuity;
        for (unsigned int c = 0; c < 3; ++c)
        {
          K[4 * b + c][4 * e + c] += diagonal;
          for (unsigned int d = 0; d < 3; ++d)
            K[4 * b + c][4 * e + d] += graddiv * gb[c] * ge[d];
          K[4 * b + c][4 * e + 3] += dx * stream * ge[c];
          K[4 * b + 3][4 * e + c] += dx * tm / rho * gb[c] * mr;
        }
        K[4 * b + 3][4 * e + 3] += dx * tm / rho * dot(gb, ge);
      }
    }
  }

  void VmsLesElement::add_neumann_face(const std::array<unsigned int, 3> &face, const std::array<double, 3> &n_area,
                                       double pressure, double beta, const Vector &U, const Vector &W, Vector &R,
                                       Matrix *K) const
  {
    // -∫ σn·v = ∫ p_N n·v - β ρ/2 ∫ min(a·n, 0) u·v, a = u (Newton) or w (semi-implicit), on the
    // 3-point rule of degree 2 (the backflow term is quadratic where the flow does not change
    // direction within the face).
    constexpr double fa = 2.0 / 3, fb = 1.0 / 6;
    constexpr double phi[3][3] = {{fa, fb, fb}, {fb, fa, fb}, {fb, fb, fa}};
    const double     area = std::sqrt(dot(n_area, n_area));
    const Vec3       n    = {n_area[0] / area, n_area[1] / area, n_area[2] / area};
    const double     half = 0.5 * beta * p.density, weight = area / 3;
    const Vector    &A    = p.newton ? U : W;
    for (unsigned int q = 0; q < 3; ++q)
    {
      Vec3 u{0, 0, 0}, a{0, 0, 0};
      for (unsigned int v = 0; v < 3; ++v)
        for (unsigned int c = 0; c < 3; ++c)
        {
          u[c] += phi[q][v] * U[4 * face[v] + c];
          a[c] += phi[q][v] * A[4 * face[v] + c];
        }
      const double an = dot(a, n), inflow = std::min(an, 0.0);
      for (unsigned int b = 0; b < 3; ++b)
        for (unsigned int c = 0; c < 3; ++c)
        {
          const unsigned int i = 4 * face[b] + c;
          R[i] += weight * phi[q][b] * (pressure * n[c] - half * inflow * u[c]);
          if (!K || an >= 0)
            continue;
          // d(min(a·n, 0) u) = (δa·n) u + (a·n) δu where a·n < 0; δa = δu with Newton, 0 otherwise.
          for (unsigned int e = 0; e < 3; ++e)
            for (unsigned int d = 0; d < 3; ++d)
              (*K)[i][4 * face[e] + d] -= weight * phi[q][b] * half * phi[q][e] *
                                          ((p.newton ? n[d] * u[c] : 0.0) + (c == d ? an : 0.0));
        }
    }
  }
} // namespace heart::mechanics
