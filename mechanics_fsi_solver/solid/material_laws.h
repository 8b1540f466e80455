#pragma once

#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/base/tensor.h>

namespace heart::mechanics
{
  using dealii::SymmetricTensor;
  using dealii::Tensor;

  /// The local fibre (f), sheet (s) and sheet-normal (n) directions, orthonormal.
  struct Frame
  {
    Tensor<1, 3> f, s, n;
  };

  /// The second Piola-Kirchhoff stress S = ∂W/∂E and the material tangent ℂ = ∂S/∂E at one point.
  struct StressResponse
  {
    SymmetricTensor<2, 3> S;
    SymmetricTensor<4, 3> C;
  };

  /// A hyperelastic law W(F): its energy, its stress and its consistent tangent.
  class MaterialLaw
  {
  public:
    virtual ~MaterialLaw() = default;
    virtual double energy(const Tensor<2, 3> &F, const Frame &frame) const = 0;
    /// Overwrites `r` with the law's S, and ℂ when `with_tangent` (a residual alone leaves ℂ
    /// as it was: the law's most expensive part); no heap allocation.
    virtual void evaluate(const Tensor<2, 3> &F, const Frame &frame, bool with_tangent, StressResponse &r) const = 0;
  };

  /// Guccione, McCulloch, Waldman 1991 (J Biomech Eng 113:42), with the reference paper's
  /// appendix A penalty: W = c/2 (e^Q - 1) + κ/2 (J - 1) log J, Q = Σ_ij a_ij (E j · i)² over
  /// i, j in {f, s, n} (a symmetric), E = (FᵀF - I)/2.
  class Guccione : public MaterialLaw
  {
  public:
    struct Parameters
    {
      double c, a_ff, a_ss, a_nn, a_fs, a_fn, a_sn, kappa;
    };
    explicit Guccione(const Parameters &p);
    double energy(const Tensor<2, 3> &F, const Frame &frame) const override;
    void   evaluate(const Tensor<2, 3> &F, const Frame &frame, bool with_tangent, StressResponse &r) const override;

  private:
    /// The six distinct (i, j) pairs with their weight a_ij (doubled off the diagonal).
    double weight[6];
    Parameters p;
  };

  /// Isochoric neo-Hookean (Ogden 1984) with the reference paper's penalty:
  /// W = μ/2 (J^(-2/3) F:F - 3) + κ/4 ((J - 1)² + log² J).
  class NeoHookean : public MaterialLaw
  {
  public:
    NeoHookean(double mu, double kappa);
    double energy(const Tensor<2, 3> &F, const Frame &frame) const override;
    void   evaluate(const Tensor<2, 3> &F, const Frame &frame, bool with_tangent, StressResponse &r) const override;

  private:
    double mu, kappa;
  };

  /// The reference paper's section 2.4.2 blend: c_buf W_G + (1 - c_buf) W_NH, with the weight
  /// set per point (c_buf = 1 away from the ring, 0 in it).
  class BlendedLaw
  {
  public:
    BlendedLaw(const MaterialLaw &anisotropic, const MaterialLaw &isotropic);
    double energy(const Tensor<2, 3> &F, const Frame &frame, double c_buf) const;
    void   evaluate(const Tensor<2, 3> &F, const Frame &frame, double c_buf, bool with_tangent, StressResponse &r) const;

  private:
    const MaterialLaw &anisotropic, &isotropic;
  };

  /// Active stress along the fibres. `normalised` is the reference paper's P_act =
  /// T_act F f0 ⊗ f0 / sqrt(I4f), i.e. S_act = T_act f0 ⊗ f0 / sqrt(I4f); otherwise Land et al.
  /// 2015 problem 3's S_act = T_a f0 ⊗ f0. Adds S_act, and its tangent when `with_tangent`, to `r`.
  /// With an active stiffness K_act (normalised form only), the tension is the stabilised
  /// T_act + K_act (λ - λ_ref), λ = sqrt(I4f): the cross-bridges' response to the fibre
  /// stretch of this step taken implicitly (docs/activation.md; Regazzoni, Quarteroni 2021).
  void add_active_stress(const Tensor<2, 3> &F, const Tensor<1, 3> &f0, double T_act, bool normalised,
                         bool with_tangent, StressResponse &r, double K_act = 0, double lambda_ref = 1);
} // namespace heart::mechanics
