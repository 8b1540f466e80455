#pragma once

#include "tet_mesh.h"

#include <deal.II/base/point.h>
#include <deal.II/base/tensor.h>

#include <array>
#include <string>
#include <vector>

namespace heart
{
  /// The fibre, sheet and sheet-normal directions of a solid case at any point of its cells.
  ///
  /// Where the case stores the coordinates of its fibre rule (a transmural and a longitudinal
  /// coordinate and the helix and sheet angles, per vertex), the rule is evaluated at the point:
  /// the directions from the gradients of the coordinates' P1 interpolants in the cell, the
  /// angles from their interpolants, as Bayer et al. 2012 (Ann Biomed Eng 40:2243) evaluate their
  /// rule per element. A helix that turns by 120-180° through a wall of one or two cells keeps
  /// its mid-wall circumferential fibres this way; interpolated frames lose them. Elsewhere (no
  /// rule, a cell touching a vertex outside the rule's region, or inside a Dirichlet set of a
  /// coordinate) the vertex frames f0, s0 are interpolated.
  class FibreField
  {
  public:
    using Frame = std::array<dealii::Tensor<1, 3>, 3>;

    /// No fibres: the Cartesian frame everywhere.
    FibreField() = default;
    /// f0, s0, n0 and, when the file has them, the rule's fields, of a case's solid_fields.h5.
    static FibreField read(const std::string &file, std::size_t n_vertices);
    /// From per-vertex fields directly (f0, s0, n0, optionally the rule's four in that order).
    explicit FibreField(std::vector<PointField> fields);

    /// The same field on a submesh: `parent[i]` is submesh vertex i's vertex here.
    FibreField restricted(const std::vector<unsigned int> &parent) const;
    bool       empty() const { return vertex_frame[0].values.empty(); }
    bool       has_rule() const { return !helix.values.empty(); }

    /// The frame at the point of unit coordinates `unit` in (coarse) cell `cell` of `mesh`.
    Frame at(const TetMesh &mesh, std::size_t cell, const dealii::Point<3> &unit) const;

  private:
    Frame interpolated(const TetMesh &mesh, std::size_t cell, const dealii::Point<3> &unit) const;
    bool  rule_applies(const std::array<unsigned int, 4> &vertices) const;

    std::array<PointField, 3> vertex_frame;
    PointField                transmural, longitudinal, helix, sheet;
  };
} // namespace heart
