// Mesh checks, files and the chamber volume on hand-made meshes with known answers.

#include "chamber_volume.h"
#include "errors.h"
#include "tet_mesh.h"

#include <gmsh.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

using namespace heart;

namespace
{
  /// The unit cube split into 6 positive tetrahedra around the diagonal 0-7 (Kuhn), material 1,
  /// its 12 boundary triangles tagged 20 (z = 0 face: 7).
  TetMesh cube()
  {
    return kuhn_box(1, 1.0, [](unsigned int axis, bool at_max) { return axis == 2 && !at_max ? 7u : 20u; });
  }

  std::string temporary(const std::string &name) { return (std::filesystem::temp_directory_path() / name).string(); }
} // namespace

TEST(TetMesh, RegularTetrahedronHasQualityOne)
{
  TetMesh m;
  m.points = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  m.cells  = {{0, 1, 2, 3}};
  if (signed_volume(m, 0) < 0)
    std::swap(m.cells[0][1], m.cells[0][2]);
  EXPECT_NEAR(mean_ratio(m, 0), 1, 1e-14);
  EXPECT_NEAR(signed_volume(m, 0), 8.0 / 3, 1e-14);
}

TEST(TetMesh, CubeStatisticsAndValidation)
{
  const TetMesh        m = cube();
  const MeshStatistics s = statistics(m);
  EXPECT_EQ(s.n_cells, 6u);
  EXPECT_NEAR(s.volume, 1, 1e-14);
  EXPECT_NEAR(s.h_min, 1, 1e-14);
  EXPECT_NEAR(s.h_max, std::sqrt(3), 1e-14);
  EXPECT_EQ(m.faces.size(), 12u);
  EXPECT_NO_THROW(validate(m, "cube", {{1}, {7, 20}, 0.1}));
}

TEST(TetMesh, ValidationNamesTheProblem)
{
  TetMesh m = cube();
  try
  {
    validate(m, "cube.msh", {{1, 2}, {}, 0.1});
    FAIL();
  }
  catch (const InputError &e)
  {
    EXPECT_NE(std::string(e.what()).find("cube.msh: no cell has the required subdomain tag 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(validate(m, "cube", {{1}, {99}, 0.1}), InputError);
  std::swap(m.cells[3][1], m.cells[3][2]); // invert one cell
  try
  {
    validate(m, "cube", {{1}, {}, 0.1});
    FAIL();
  }
  catch (const InputError &e)
  {
    EXPECT_NE(std::string(e.what()).find("cell 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("inverted"), std::string::npos) << e.what();
  }
  TetMesh stray = cube();
  stray.faces.push_back({0, 3, 5}); // three vertices of the mesh, not a cell face
  stray.face_ids.push_back(20);
  EXPECT_THROW(validate(stray, "cube", {{1}, {}, 0.1}), InputError);
}

TEST(TetMesh, ConformityOnSigma)
{
  const TetMesh a = cube();
  TetMesh       b = cube();
  EXPECT_NO_THROW(check_conforming(a, "a", b, "b", 20, 1e-9));
  b.points[7][0] += 1e-6; // one interface vertex moved beyond the tolerance
  try
  {
    check_conforming(a, "a.msh", b, "b.msh", 20, 1e-9);
    FAIL();
  }
  catch (const InputError &e)
  {
    EXPECT_NE(std::string(e.what()).find("do not conform"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(1, 1, 1)"), std::string::npos) << e.what();
  }
}

TEST(TetMesh, MshAndVtuFilesKeepVerticesCellsAndTags)
{
  const TetMesh m = cube();
  for (const std::string ext : {".msh", ".vtu"})
  {
    const std::string file = temporary("heart_cube" + ext);
    if (ext == ".msh")
      write_msh(m, file);
    else
      write_vtu(m, file);
    const TetMesh r = read_mesh(file, {{1, 4}});
    ASSERT_EQ(r.cells.size(), m.cells.size()) << ext;
    // Case fields are stored in the written mesh's vertex order: the reader must keep it.
    ASSERT_EQ(r.points.size(), m.points.size()) << ext;
    for (std::size_t v = 0; v < m.points.size(); ++v)
      EXPECT_EQ(r.points[v], m.points[v]) << ext << ": vertex " << v;
    for (std::size_t c = 0; c < m.cells.size(); ++c)
    {
      EXPECT_EQ(r.materials[c], 4u) << "tag map applied";
      for (int i = 0; i < 4; ++i)
        for (int d = 0; d < 3; ++d)
          EXPECT_EQ(r.points[r.cells[c][i]][d], m.points[m.cells[c][i]][d]);
    }
    if (ext == ".msh")
    {
      ASSERT_EQ(r.faces.size(), m.faces.size());
      EXPECT_EQ(std::count(r.face_ids.begin(), r.face_ids.end(), 7u), 2);
    }
    std::remove(file.c_str());
  }
  EXPECT_THROW(read_mesh(temporary("heart_no_such_mesh.msh"), {}), InputError);
  EXPECT_THROW(parse_tag_map("7:1, 8", "Tag map"), InputError);
  EXPECT_EQ(parse_tag_map(" 7:1, 8:20 ", "Tag map").at(8), 20u);
}

TEST(TetMesh, MshReaderKeepsTheVertexOrderOfAnInteriorFirstMesh)
{
  // Vertex 0 is interior: only cells use it, the tagged faces use 1-4. gmsh lists the nodes of
  // faces first, so a reader that keeps gmsh's order would move it, and every per-vertex case
  // field (fibres, c_buf) would land on another vertex.
  TetMesh m;
  m.points = {{0.25, 0.25, 0.25}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.cells  = {{0, 2, 3, 4}, {1, 0, 3, 4}, {1, 2, 0, 4}, {1, 2, 3, 0}};
  m.materials.assign(4, 1);
  m.faces    = {{2, 3, 4}, {1, 3, 4}, {1, 2, 4}, {1, 2, 3}};
  m.face_ids = {20, 20, 20, 20};
  const std::string file = temporary("heart_interior_first.msh");
  write_msh(m, file);
  const TetMesh r = read_mesh(file, {});
  std::remove(file.c_str());
  ASSERT_EQ(r.points.size(), m.points.size());
  for (std::size_t v = 0; v < m.points.size(); ++v)
    EXPECT_EQ(r.points[v], m.points[v]) << "vertex " << v;
  EXPECT_EQ(r.cells, m.cells);
}

TEST(TetMesh, FieldsRoundTripAndLengthCheck)
{
  const std::string file = temporary("heart_fields.h5");
  write_fields(file, {{"f0", 3, {1, 0, 0, 0, 1, 0}}, {"psi", 1, {0.25, 0.75}}});
  const PointField f0 = read_field(file, "f0", 2);
  EXPECT_EQ(f0.components, 3u);
  EXPECT_EQ(f0.values[4], 1);
  EXPECT_EQ(read_field(file, "psi", 2).values[1], 0.75);
  EXPECT_THROW(read_field(file, "psi", 3), InputError);
  EXPECT_THROW(read_field(file, "c_buf", 2), InputError);
  std::remove(file.c_str());
}

TEST(ChamberVolume, ClosedCubeAndCubeWithOpenLid)
{
  const TetMesh m = cube();
  // Outward faces of the cells: the enclosed volume of the cube itself is +1.
  auto all = oriented_faces(m, 20);
  const auto lid = oriented_faces(m, 7);
  all.insert(all.end(), lid.begin(), lid.end());
  EXPECT_NEAR(enclosed_volume(m.points, all), 1, 1e-14);
  // Without the z = 0 face the open square loop is closed by a fan: still exact.
  EXPECT_NEAR(enclosed_volume(m.points, oriented_faces(m, 20)), 1, 1e-14);
  // Deformed coordinates: stretch z by 2.
  std::vector<Point3> stretched = m.points;
  for (Point3 &p : stretched)
    p[2] *= 2;
  EXPECT_NEAR(enclosed_volume(stretched, oriented_faces(m, 20)), 2, 1e-14);
}

namespace
{
  std::string base64(const std::vector<unsigned char> &bytes)
  {
    static const char *alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string        out;
    for (std::size_t i = 0; i < bytes.size(); i += 3)
    {
      const std::size_t  left = bytes.size() - i;
      const unsigned int n    = (bytes[i] << 16) | ((left > 1 ? bytes[i + 1] : 0) << 8) | (left > 2 ? bytes[i + 2] : 0);
      out += alphabet[(n >> 18) & 63];
      out += alphabet[(n >> 12) & 63];
      out += left > 1 ? alphabet[(n >> 6) & 63] : '=';
      out += left > 2 ? alphabet[n & 63] : '=';
    }
    return out;
  }

  /// One inline-binary DataArray as VTK writes it: a UInt32 byte count, then the raw values.
  template <typename T>
  std::string binary_array(const std::string &attributes, const std::vector<T> &values)
  {
    std::vector<unsigned char> bytes(4 + values.size() * sizeof(T));
    const std::uint32_t        size = values.size() * sizeof(T);
    std::memcpy(bytes.data(), &size, 4);
    std::memcpy(bytes.data() + 4, values.data(), size);
    return "<DataArray " + attributes + " format=\"binary\">" + base64(bytes) + "</DataArray>\n";
  }
} // namespace

TEST(TetMesh, ReadsBinaryVtuWithTrianglesAsFaces)
{
  const TetMesh cube_mesh = cube();
  std::vector<float> points;
  for (const Point3 &p : cube_mesh.points)
    points.insert(points.end(), p.begin(), p.end());
  std::vector<std::int64_t> connectivity, offsets;
  std::vector<std::uint8_t> types;
  std::vector<std::int32_t> tags;
  for (std::size_t c = 0; c < cube_mesh.cells.size(); ++c)
  {
    connectivity.insert(connectivity.end(), cube_mesh.cells[c].begin(), cube_mesh.cells[c].end());
    offsets.push_back(connectivity.size()), types.push_back(10), tags.push_back(3);
  }
  connectivity.insert(connectivity.end(), cube_mesh.faces[0].begin(), cube_mesh.faces[0].end());
  offsets.push_back(connectivity.size()), types.push_back(5), tags.push_back(9);
  const std::string file = temporary("heart_binary.vtu");
  std::ofstream(file) << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
                         "byte_order=\"LittleEndian\" header_type=\"UInt32\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"8\" "
                         "NumberOfCells=\"7\">\n<Points>\n"
                      << binary_array("type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\"", points)
                      << "</Points>\n<Cells>\n" << binary_array("type=\"Int64\" Name=\"connectivity\"", connectivity)
                      << binary_array("type=\"Int64\" Name=\"offsets\"", offsets)
                      << binary_array("type=\"UInt8\" Name=\"types\"", types)
                      << "</Cells>\n<CellData>\n" << binary_array("type=\"Int32\" Name=\"gmsh:physical\"", tags)
                      << "</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  const TetMesh m = read_mesh(file, {{3, 1}, {9, 20}}, "gmsh:physical");
  ASSERT_EQ(m.cells.size(), 6u);
  ASSERT_EQ(m.faces.size(), 1u);
  EXPECT_EQ(m.materials[0], 1u);
  EXPECT_EQ(m.face_ids[0], 20u);
  EXPECT_EQ(m.points[7][2], 1.0f);
  EXPECT_NO_THROW(validate(m, file, {{1}, {20}, 0.1}));
  EXPECT_THROW(read_mesh(file, {}, "material"), InputError) << "a missing tag array is named";
  std::remove(file.c_str());
}

TEST(TetMesh, ReadsAGmshFourFileWithPhysicalGroups)
{
  // A file as a user's gmsh session writes it: MSH 4.1, a volume group 7 and a surface group 8.
  const std::string file = temporary("heart_user.msh");
  gmsh::initialize();
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::model::add("user");
  gmsh::model::occ::addBox(0, 0, 0, 1, 1, 1);
  gmsh::model::occ::synchronize();
  gmsh::model::addPhysicalGroup(3, {1}, 7);
  gmsh::model::addPhysicalGroup(2, {1}, 8);
  gmsh::option::setNumber("Mesh.MeshSizeMax", 0.4);
  gmsh::model::mesh::generate(3);
  gmsh::option::setNumber("Mesh.MshFileVersion", 4.1);
  gmsh::write(file);
  gmsh::finalize();
  const TetMesh m = read_mesh(file, parse_tag_map("7:1, 8:20", "Tag map"));
  EXPECT_NO_THROW(validate(m, file, {{1}, {20}, 0.05}));
  EXPECT_NEAR(statistics(m).volume, 1, 1e-12);
  std::remove(file.c_str());
}
