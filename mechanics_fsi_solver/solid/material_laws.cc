#include "material_laws.h"

#include <cmath>

namespace heart::mechanics
{
  namespace
  {

    SymmetricTensor<2, 3> right_cauchy_green(const Tensor<2, 3> &F)
    {
      return dealii::symmetrize(dealii::transpose(F) * F);
    }

    // The storage of SymmetricTensor<4, 3> is a 6 x 6 table over the index pairs 00, 11, 22, 01,
    // 02, 12 (the rank-2 order), holding the tensor's components. Filling it through these raw
    // entries is several times faster than deal.II's generic outer_product, which was the
    // largest single cost of the assembly.
    constexpr unsigned int pair[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};

    /// ℂ += s a ⊗ b
    void add_outer(double s, const SymmetricTensor<2, 3> &a, const SymmetricTensor<2, 3> &b, SymmetricTensor<4, 3> &C)
    {
      for (unsigned int I = 0; I < 6; ++I)
      {
        const double sa = s * a.access_raw_entry(I);
        for (unsigned int J = 0; J < 6; ++J)
          C.access_raw_entry(6 * I + J) += sa * b.access_raw_entry(J);
      }
    }

    /// ℂ += s 𝕀_{C⁻¹}, (𝕀)_ijkl = (C⁻¹_ik C⁻¹_jl + C⁻¹_il C⁻¹_jk) / 2, the negative of ∂C⁻¹/∂C.
    void add_inverse_product(double s, const SymmetricTensor<2, 3> &Ci, SymmetricTensor<4, 3> &C)
    {
      for (unsigned int I = 0; I < 6; ++I)
      {
        const unsigned int i = pair[I][0], j = pair[I][1];
        for (unsigned int J = 0; J < 6; ++J)
        {
          const unsigned int k = pair[J][0], l = pair[J][1];
          C.access_raw_entry(6 * I + J) += 0.5 * s * (Ci[i][k] * Ci[j][l] + Ci[i][l] * Ci[j][k]);
        }
      }
    }

    /// Adds the stress and tangent of a volumetric energy U(J), given U'(J) and U''(J):
    /// S = J U' C⁻¹, ℂ = (J U' + J² U'') C⁻¹ ⊗ C⁻¹ - 2 J U' 𝕀_{C⁻¹}.
    void add_volumetric(double J, double dU, double d2U, const SymmetricTensor<2, 3> &Ci, bool with_tangent,
                        StressResponse &r)
    {
      r.S += J * dU * Ci;
      if (!with_tangent)
        return;
      add_outer(J * dU + J * J * d2U, Ci, Ci, r.C);
      add_inverse_product(-2 * J * dU, Ci, r.C);
    }

    /// sym(a ⊗ b)
    SymmetricTensor<2, 3> sym_outer(const Tensor<1, 3> &a, const Tensor<1, 3> &b)
    {
      return dealii::symmetrize(dealii::outer_product(a, b));
    }
  } // namespace

  Guccione::Guccione(const Parameters &parameters)
    : weight{parameters.a_ff, parameters.a_ss, parameters.a_nn, 2 * parameters.a_fs, 2 * parameters.a_fn,
             2 * parameters.a_sn}
    , p(parameters)
  {}

  double Guccione::energy(const Tensor<2, 3> &F, const Frame &frame) const
  {
    const SymmetricTensor<2, 3> E = 0.5 * (right_cauchy_green(F) - dealii::unit_symmetric_tensor<3>());
    const Tensor<1, 3>         *r[3] = {&frame.f, &frame.s, &frame.n};
    const unsigned int          pairs[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
    double                      Q = 0;
    for (unsigned int k = 0; k < 6; ++k)
    {
      const double e = *r[pairs[k][0]] * (E * *r[pairs[k][1]]);
      Q += weight[k] * e * e;
    }
    const double J = dealii::determinant(F);
    return 0.5 * p.c * (std::exp(Q) - 1) + 0.5 * p.kappa * (J - 1) * std::log(J);
  }

  void Guccione::evaluate(const Tensor<2, 3> &F, const Frame &frame, bool with_tangent, StressResponse &r) const
  {
    // Q = Σ_k w_k (E : M_k)² with M_k = sym(r_i ⊗ r_j): S = c e^Q A with A = Σ w_k (E:M_k) M_k,
    // ℂ = c e^Q (2 A ⊗ A + Σ w_k M_k ⊗ M_k).
    const SymmetricTensor<2, 3> C = right_cauchy_green(F);
    const SymmetricTensor<2, 3> E = 0.5 * (C - dealii::unit_symmetric_tensor<3>());
    const Tensor<1, 3>         *d[3] = {&frame.f, &frame.s, &frame.n};
    const unsigned int          pairs[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
    SymmetricTensor<2, 3>       A, M[6];
    double                      Q = 0;
    for (unsigned int k = 0; k < 6; ++k)
    {
      M[k]           = sym_outer(*d[pairs[k][0]], *d[pairs[k][1]]);
      const double e = E * M[k];
      Q += weight[k] * e * e;
      A += weight[k] * e * M[k];
    }
    const double scale = p.c * std::exp(Q);
    r.S                = scale * A;
    if (with_tangent)
    {
      r.C = 0;
      add_outer(2 * scale, A, A, r.C);
      for (unsigned int k = 0; k < 6; ++k)
        add_outer(scale * weight[k], M[k], M[k], r.C);
    }
    // U = κ/2 (J - 1) log J: U' = κ/2 (log J + 1 - 1/J), U'' = κ/2 (1/J + 1/J²).
    const double J = dealii::determinant(F);
    add_volumetric(J, 0.5 * p.kappa * (std::log(J) + 1 - 1 / J), 0.5 * p.kappa * (1 / J + 1 / (J * J)),
                   dealii::invert(C), with_tangent, r);
  }

  NeoHookean::NeoHookean(double mu, double kappa)
    : mu(mu)
    , kappa(kappa)
  {}

  double NeoHookean::energy(const Tensor<2, 3> &F, const Frame &) const
  {
    const double J = dealii::determinant(F);
    return 0.5 * mu * (std::pow(J, -2.0 / 3) * dealii::scalar_product(F, F) - 3) +
           0.25 * kappa * ((J - 1) * (J - 1) + std::log(J) * std::log(J));
  }

  void NeoHookean::evaluate(const Tensor<2, 3> &F, const Frame &, bool with_tangent, StressResponse &r) const
  {
    const SymmetricTensor<2, 3> C  = right_cauchy_green(F);
    const SymmetricTensor<2, 3> Ci = dealii::invert(C);
    const SymmetricTensor<2, 3> I  = dealii::unit_symmetric_tensor<3>();
    const double                J = dealii::determinant(F), I1 = dealii::trace(C), g = mu * std::pow(J, -2.0 / 3);
    // S_iso = μ J^(-2/3) (I - I1/3 C⁻¹), and its derivative 2 ∂S_iso/∂C.
    r.S = g * (I - I1 / 3 * Ci);
    if (with_tangent)
    {
      r.C = 0;
      add_outer(-2.0 / 3 * g, I, Ci, r.C);
      add_outer(-2.0 / 3 * g, Ci, I, r.C);
      add_outer(2.0 / 9 * g * I1, Ci, Ci, r.C);
      add_inverse_product(2.0 / 3 * g * I1, Ci, r.C);
    }
    // U = κ/4 ((J - 1)² + log² J): U' = κ/2 (J - 1 + log J / J), U'' = κ/2 (1 + (1 - log J) / J²).
    add_volumetric(J, 0.5 * kappa * (J - 1 + std::log(J) / J), 0.5 * kappa * (1 + (1 - std::log(J)) / (J * J)), Ci,
                   with_tangent, r);
  }

  BlendedLaw::BlendedLaw(const MaterialLaw &anisotropic, const MaterialLaw &isotropic)
    : anisotropic(anisotropic)
    , isotropic(isotropic)
  {}

  double BlendedLaw::energy(const Tensor<2, 3> &F, const Frame &frame, double c) const
  {
    return (c > 0 ? c * anisotropic.energy(F, frame) : 0) + (c < 1 ? (1 - c) * isotropic.energy(F, frame) : 0);
  }

  void BlendedLaw::evaluate(const Tensor<2, 3> &F, const Frame &frame, double c, bool with_tangent,
                            StressResponse &r) const
  {
    if (c >= 1)
      return anisotropic.evaluate(F, frame, with_tangent, r);
    if (c <= 0)
      return isotropic.evaluate(F, frame, with_tangent, r);
    StressResponse other;
    anisotropic.evaluate(F, frame, with_tangent, r);
    isotropic.evaluate(F, frame, with_tangent, other);
    r.S = c * r.S + (1 - c) * other.S;
    if (with_tangent)
      r.C = c * r.C + (1 - c) * other.C;
  }

  void add_active_stress(const Tensor<2, 3> &F, const Tensor<1, 3> &f0, double T, bool normalised, bool with_tangent,
                         StressResponse &r, double K, double lambda_ref)
  {
    const SymmetricTensor<2, 3> ff = sym_outer(f0, f0);
    if (!normalised)
    {
      r.S += T * ff;
      return;
    }
    // S = T_eff ff / λ, λ = sqrt(I4f), I4f = f0·C f0 = 1 + 2 ff:E, so ∂λ/∂E = ff / λ and
    // ∂S/∂E = (K / λ² - T_eff / λ³) ff ⊗ ff with T_eff = T + K (λ - λ_ref).
    const double lambda = (F * f0).norm();
    const double T_eff  = T + K * (lambda - lambda_ref);
    r.S += T_eff / lambda * ff;
    if (with_tangent)
      add_outer(K / (lambda * lambda) - T_eff / (lambda * lambda * lambda), ff, ff, r.C);
  }
} // namespace heart::mechanics
