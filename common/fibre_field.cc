#include "fibre_field.h"

#include "errors.h"
#include "fibre_rules.h"

#include <cmath>

namespace heart
{
  namespace
  {
    PointField restrict_field(const PointField &all, const std::vector<unsigned int> &parent)
    {
      PointField part{all.name, all.components, std::vector<double>(all.components * parent.size())};
      for (std::size_t i = 0; i < parent.size(); ++i)
        for (unsigned int c = 0; c < all.components; ++c)
          part.values[all.components * i + c] = all.values[all.components * parent[i] + c];
      return part;
    }
  } // namespace

  FibreField::FibreField(std::vector<PointField> fields)
  {
    if (fields.size() != 3 && fields.size() != 7)
      throw RunError("FibreField: expected f0, s0, n0 and optionally the rule's 4 fields, got " +
                     std::to_string(fields.size()));
    for (unsigned int k = 0; k < 3; ++k)
      vertex_frame[k] = std::move(fields[k]);
    if (fields.size() == 7)
      transmural = std::move(fields[3]), longitudinal = std::move(fields[4]), helix = std::move(fields[5]),
      sheet = std::move(fields[6]);
  }

  FibreField FibreField::read(const std::string &file, std::size_t n)
  {
    std::vector<PointField> fields;
    for (const char *name : {"f0", "s0", "n0"})
      fields.push_back(read_field(file, name, n));
    // Cases of the Cartesian rule (slab, beam) have no rule coordinates.
    if (has_field(file, fibre_rule_fields[0]))
      for (const char *name : fibre_rule_fields)
        fields.push_back(read_field(file, name, n));
    return FibreField(std::move(fields));
  }

  FibreField FibreField::restricted(const std::vector<unsigned int> &parent) const
  {
    std::vector<PointField> fields;
    for (const PointField &f : vertex_frame)
      fields.push_back(restrict_field(f, parent));
    if (has_rule())
      for (const PointField *f : {&transmural, &longitudinal, &helix, &sheet})
        fields.push_back(restrict_field(*f, parent));
    return FibreField(std::move(fields));
  }

  bool FibreField::rule_applies(const std::array<unsigned int, 4> &v) const
  {
    if (!has_rule())
      return false;
    for (unsigned int k = 0; k < 4; ++k)
      if (transmural.values[v[k]] < 0)
        return false;
    return true;
  }

  FibreField::Frame FibreField::at(const TetMesh &mesh, std::size_t cell, const dealii::Point<3> &unit) const
  {
    if (empty())
      return {{dealii::Tensor<1, 3>({1, 0, 0}), dealii::Tensor<1, 3>({0, 1, 0}), dealii::Tensor<1, 3>({0, 0, 1})}};
    const auto &v = mesh.cells[cell];
    if (!rule_applies(v))
      return interpolated(mesh, cell, unit);
    // P1 gradients: with the edges e_k = x_k - x_0 as the columns of J, J^T ∇φ = (φ_k - φ_0).
    dealii::Tensor<2, 3> J;
    for (unsigned int k = 0; k < 3; ++k)
      for (unsigned int d = 0; d < 3; ++d)
        J[d][k] = mesh.points[v[k + 1]][d] - mesh.points[v[0]][d];
    const dealii::Tensor<2, 3> inverse_transpose = dealii::invert(dealii::transpose(J));
    auto gradient = [&](const PointField &phi) {
      dealii::Tensor<1, 3> jump;
      for (unsigned int k = 0; k < 3; ++k)
        jump[k] = phi.values[v[k + 1]] - phi.values[v[0]];
      const dealii::Tensor<1, 3> g = inverse_transpose * jump;
      return Point3{g[0], g[1], g[2]};
    };
    const double lambda[4] = {1 - unit[0] - unit[1] - unit[2], unit[0], unit[1], unit[2]};
    double       alpha = 0, beta = 0;
    for (unsigned int k = 0; k < 4; ++k)
      alpha += lambda[k] * helix.values[v[k]], beta += lambda[k] * sheet.values[v[k]];
    const auto frame = rotated_frame(gradient(transmural), gradient(longitudinal), alpha, beta);
    if (!frame)
      return interpolated(mesh, cell, unit);
    auto tensor = [](const Point3 &x) { return dealii::Tensor<1, 3>({x[0], x[1], x[2]}); };
    return {{tensor(frame->f), tensor(frame->s), tensor(frame->n)}};
  }

  FibreField::Frame FibreField::interpolated(const TetMesh &mesh, std::size_t cell, const dealii::Point<3> &x) const
  {
    // Fibres and sheets are axes, not arrows: f and -f are the same fibre, and neighbouring
    // vertices may carry either sign (the Land ellipsoid's helix turns f into -f through the
    // wall, so a cell across the wall holds both, and their plain interpolant cancels). Each
    // vertex's vectors are signed as the nearest vertex's before they are interpolated. (The
    // dominant axis of the interpolated f ⊗ f would not need the signs, but it is undefined
    // between two vertices 90° apart, which a cell across the Land wall at h = 1.5 mm has.)
    const auto  &v         = mesh.cells[cell];
    const double lambda[4] = {1 - x[0] - x[1] - x[2], x[0], x[1], x[2]};
    unsigned int nearest   = 0;
    for (unsigned int k = 1; k < 4; ++k)
      nearest = lambda[k] > lambda[nearest] ? k : nearest;
    const auto interpolant = [&](const PointField &field) {
      dealii::Tensor<1, 3> sum;
      for (unsigned int k = 0; k < 4; ++k)
      {
        double along = 0;
        for (unsigned int a = 0; a < 3; ++a)
          along += field.values[3 * v[k] + a] * field.values[3 * v[nearest] + a];
        for (unsigned int a = 0; a < 3; ++a)
          sum[a] += (along < 0 ? -lambda[k] : lambda[k]) * field.values[3 * v[k] + a];
      }
      return sum;
    };
    dealii::Tensor<1, 3> f = interpolant(vertex_frame[0]), s = interpolant(vertex_frame[1]);
    f /= f.norm();
    s -= (s * f) * f;
    s /= s.norm();
    if (!std::isfinite(f.norm() + s.norm()))
      throw RunError("fibres: the interpolated fibre frame of cell " + std::to_string(cell) + " vanishes");
    return {{f, s, dealii::cross_product_3d(f, s)}};
  }
} // namespace heart
