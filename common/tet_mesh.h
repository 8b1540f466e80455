#pragma once

#include <array>
#include <functional>
#include <map>
#include <set>
#include <unordered_map>
#include <string>
#include <vector>

namespace heart
{
  using Point3 = std::array<double, 3>;

  /// A tetrahedral mesh as files hold it: vertices, cells with a material id (mesh_tags.h) and
  /// tagged boundary triangles. Vertex order is the file's order, and every per-vertex field of
  /// a case folder is stored in that order.
  struct TetMesh
  {
    std::vector<Point3>                      points;
    std::vector<std::array<unsigned int, 4>> cells;
    std::vector<unsigned int>                materials; ///< one per cell
    std::vector<std::array<unsigned int, 3>> faces;
    std::vector<unsigned int>                face_ids;  ///< one per face

    /// The mesh scaled by a factor (e.g. 1e-3 from mm to m).
    void scale(double factor);
  };

  /// The figures of the reference paper's Table 1, plus the worst cell.
  struct MeshStatistics
  {
    std::size_t  n_vertices = 0, n_cells = 0;
    double       h_min = 0, h_avg = 0, h_max = 0; ///< edge lengths
    double       volume = 0;
    double       worst_quality = 1; ///< mean-ratio quality: 1 regular, 0 degenerate
    std::size_t  worst_cell = 0;
    double       min_volume = 0;    ///< signed; <= 0 means an inverted or flat cell
    std::size_t  min_volume_cell = 0;
  };

  double         signed_volume(const TetMesh &mesh, std::size_t cell);
  /// Mean-ratio quality 12 (3V)^(2/3) / Σ l_e² (Liu & Joe 1994): 1 for the regular tetrahedron.
  double         mean_ratio(const TetMesh &mesh, std::size_t cell);
  MeshStatistics statistics(const TetMesh &mesh);
  /// Whether x lies in a cell of the mesh, up to `tolerance` of a cell's size (a point on the
  /// faceted surface of a curved boundary counts). A scan of every cell: for set-up checks.
  bool contains(const TetMesh &mesh, const Point3 &x, double tolerance = 1e-6);
  /// One table row in the paper's Table 1 format (lengths printed in mm).
  std::string    statistics_row(const std::string &name, const MeshStatistics &s);
  std::string    statistics_header();

  /// What a mesh must satisfy before any solver uses it.
  struct MeshRequirements
  {
    std::vector<unsigned int> materials;  ///< each must own at least one cell
    std::vector<unsigned int> boundaries; ///< each must tag at least one face
    double                    min_quality = 0.02;
  };
  /// Throws InputError naming the file and the first violation: a missing tag, an inverted or
  /// degenerate cell (with its index, position and quality), or a face that is not a cell face.
  void validate(const TetMesh &mesh, const std::string &source, const MeshRequirements &required);

  /// The vertices of the faces tagged `id`, sorted.
  std::vector<unsigned int> face_vertices(const TetMesh &mesh, unsigned int id);

  /// Every face of every cell, each as its sorted vertex triple.
  std::set<std::array<unsigned int, 3>> cell_faces(const TetMesh &mesh);

  /// The box [0, size]³ cut into n³ cubes of six positive tetrahedra each (Kuhn's subdivision),
  /// material 1, its boundary triangles tagged by `face_id(axis, at_max)` (axis 0-2; at_max: on
  /// the face x_axis = size). For tests and manufactured problems.
  TetMesh kuhn_box(unsigned int n, double size, const std::function<unsigned int(unsigned int, bool)> &face_id);
  /// The cells whose material passes the filter, with their own vertex numbering, and the faces
  /// that lie on them. `global_vertex` (if given) receives the parent index of every vertex.
  TetMesh submesh(const TetMesh &mesh, const std::function<bool(unsigned int)> &keep_material,
                  std::vector<unsigned int> *global_vertex = nullptr);

  /// Checks that the faces tagged `interface_id` of the two meshes have the same vertices
  /// (within tol) and the same triangles. Throws InputError naming both files otherwise.
  /// Returns each interface vertex of a with its twin in b.
  std::unordered_map<unsigned int, unsigned int> check_conforming(const TetMesh &a, const std::string &a_source,
                                                                  const TetMesh &b, const std::string &b_source,
                                                                  unsigned int interface_id, double tol);

  /// A named per-vertex field with 1 or 3 components, stored vertex-major.
  struct PointField
  {
    std::string         name;
    unsigned int        components = 1;
    std::vector<double> values;
  };

  /// gmsh MSH 2.2 ASCII with physical ids = our tags (deal.II and gmsh read it).
  void write_msh(const TetMesh &mesh, const std::string &file);
  /// VTK XML unstructured grid (ASCII) with cell data "material" and the point fields.
  void write_vtu(const TetMesh &mesh, const std::string &file,
                 const std::vector<PointField> &fields = {});

  /// The nodes of the current gmsh model in tag order, appended to `points`; returns gmsh's node
  /// tag -> index.
  std::unordered_map<std::size_t, unsigned int> read_gmsh_nodes(std::vector<Point3> &points);

  /// Reads a user mesh: gmsh .msh (any version gmsh reads, physical groups as tags) or VTK .vtu
  /// (ASCII or inline base64; cell data `tag_array` as tags, triangles as boundary faces).
  /// `tag_map` renames file tags to ours (file tag -> our tag); unmapped tags are kept.
  TetMesh read_mesh(const std::string &file, const std::map<unsigned int, unsigned int> &tag_map,
                    const std::string &tag_array = "material");
  /// Parses "7:1, 8:2" into a tag map; throws InputError naming `key` on a malformed entry.
  std::map<unsigned int, unsigned int> parse_tag_map(const std::string &text, const std::string &key);

  /// Per-vertex fields in HDF5, one dataset per field (n_vertices x components).
  void write_fields(const std::string &file, const std::vector<PointField> &fields);
  /// Reads the named field; throws InputError naming file and field if it is missing or its
  /// length does not match n_vertices.
  PointField read_field(const std::string &file, const std::string &name, std::size_t n_vertices);
  /// Whether the field file has the named field (an InputError if the file cannot be opened).
  bool has_field(const std::string &file, const std::string &name);
} // namespace heart
