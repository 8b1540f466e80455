#include "fibre_field.h"
#include "fibre_rules.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace heart;

namespace
{
  /// One tetrahedron with the frame (f, s) given per vertex.
  struct Cell
  {
    TetMesh                   mesh;
    std::array<PointField, 3> frame;

    FibreField fibres() const { return FibreField({frame[0], frame[1], frame[2]}); }

    Cell(const std::array<Point3, 4> &f, const std::array<Point3, 4> &s)
    {
      mesh.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
      mesh.cells  = {{0, 1, 2, 3}};
      for (unsigned int k = 0; k < 3; ++k)
        frame[k].components = 3;
      for (unsigned int v = 0; v < 4; ++v)
        for (unsigned int c = 0; c < 3; ++c)
        {
          frame[0].values.push_back(f[v][c]);
          frame[1].values.push_back(s[v][c]);
          frame[2].values.push_back(0);
        }
    }
  };
} // namespace

TEST(FibreFrame, AxesOfEitherSignDoNotCancel)
{
  // The Land ellipsoid's helix: +e_z on one side of the wall, -e_z on the other.
  const Cell   cell({{{0, 0, 1}, {0, 0, 1}, {0, 0, -1}, {0, 0, -1}}}, {{{1, 0, 0}, {-1, 0, 0}, {1, 0, 0}, {1, 0, 0}}});
  const auto   frame = cell.fibres().at(cell.mesh, 0, dealii::Point<3>(0.2, 0.3, 0.3));
  EXPECT_NEAR(std::abs(frame[0][2]), 1, 1e-14);
  EXPECT_NEAR(std::abs(frame[1][0]), 1, 1e-14);
  EXPECT_NEAR(std::abs(frame[2][1]), 1, 1e-14);
  // Signed as the nearest vertex: vertex 2, whose fibre is -e_z.
  const auto near_vertex_2 = cell.fibres().at(cell.mesh, 0, dealii::Point<3>(0.1, 0.6, 0.1));
  EXPECT_NEAR(near_vertex_2[0][2], -1, 1e-14);
}

TEST(FibreFrame, AgreeingVerticesGiveTheNormalisedInterpolant)
{
  const Cell cell({{{1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {1, 0, 0}}}, {{{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}}});
  // The middle of the edge from vertex 0 to vertex 1.
  const auto frame = cell.fibres().at(cell.mesh, 0, dealii::Point<3>(0.5, 0, 0));
  EXPECT_NEAR(frame[0][0], std::sqrt(0.5), 1e-14);
  EXPECT_NEAR(frame[0][1], std::sqrt(0.5), 1e-14);
  EXPECT_NEAR(frame[1][2], 1, 1e-14);
  EXPECT_NEAR(frame[0] * frame[1], 0, 1e-14);
}

TEST(FibreField, EvaluatesTheRuleAtThePointFromTheCellsCoordinates)
{
  // Transmural coordinate d = x, longitudinal z, helix 60° - 120° d: e_T = e_x, e_L = e_z,
  // e_C = e_L x e_T = e_y. The vertex frames (all e_x) are deliberately wrong: the rule must not
  // read them.
  Cell cell({{{1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}}}, {{{0, 1, 0}, {0, 1, 0}, {0, 1, 0}, {0, 1, 0}}});
  std::vector<PointField> fields(cell.frame.begin(), cell.frame.end());
  PointField d{"transmural", 1, {}}, l{"longitudinal", 1, {}}, helix{"helix", 1, {}}, sheet{"sheet", 1, {}};
  for (const Point3 &x : cell.mesh.points)
  {
    d.values.push_back(x[0]), l.values.push_back(x[2]);
    helix.values.push_back(60 - 120 * x[0]), sheet.values.push_back(0);
  }
  fields.insert(fields.end(), {d, l, helix, sheet});
  const FibreField fibres(fields);
  ASSERT_TRUE(fibres.has_rule());
  for (const double x : {0.25, 0.5, 0.1})
  {
    const double alpha = (60 - 120 * x) * M_PI / 180;
    const auto   frame = fibres.at(cell.mesh, 0, dealii::Point<3>(x, 0.2, 0.1));
    EXPECT_NEAR(frame[0][0], 0, 1e-14);
    EXPECT_NEAR(frame[0][1], std::cos(alpha), 1e-14) << x;
    EXPECT_NEAR(frame[0][2], std::sin(alpha), 1e-14) << x;
    EXPECT_NEAR(frame[1][0], 1, 1e-14) << "the sheet is the wall normal";
  }
  // A vertex outside the rule's region: the cell falls back to its vertex frames.
  fields[3].values[2] = -1;
  EXPECT_NEAR(FibreField(fields).at(cell.mesh, 0, dealii::Point<3>(0.5, 0.2, 0.1))[0][0], 1, 1e-14);
}
