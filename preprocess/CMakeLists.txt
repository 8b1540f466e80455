# The preprocessing program: geometry (gmsh C++ API, OpenCASCADE) and the rule-based fields.
add_library(preprocessing STATIC
  geometries.cc
  gmsh_model.cc
  laplace_problem.cc
  occ_shapes.cc
  solid_fields.cc
  valve_surfaces.cc
)
target_include_directories(preprocessing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(preprocessing heart_mesh heart_common)
deal_ii_setup_target(preprocessing)

add_executable(preprocess preprocess.cc)
target_link_libraries(preprocess preprocessing)
deal_ii_setup_target(preprocess)
set_target_properties(preprocess PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# deal.II's flags warn on brace elision, which std::array aggregate initialisation relies on.
target_compile_options(preprocessing PRIVATE -Wno-missing-braces)
target_compile_options(preprocess PRIVATE -Wno-missing-braces)
