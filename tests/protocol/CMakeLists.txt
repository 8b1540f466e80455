# Test participants: real MPI programs using coupling_lib as the solvers do. They install
# next to the real programs so that the launcher finds them by their participant's name
# only inside the protocol tests (which run them by path).
add_executable(fake_fsi fake_fsi.cc)
target_link_libraries(fake_fsi circulation_model)
deal_ii_setup_target(fake_fsi)

add_executable(fake_wall fake_wall.cc)
target_link_libraries(fake_wall heart_common)
deal_ii_setup_target(fake_wall)

foreach(role mechanics ale)
  add_executable(mesh_pair_${role} mesh_pair.cc)
  target_compile_definitions(mesh_pair_${role} PRIVATE MESH_PAIR_PARTICIPANT="${role}")
  target_link_libraries(mesh_pair_${role} heart_common)
  deal_ii_setup_target(mesh_pair_${role})
endforeach()

set_target_properties(fake_fsi fake_wall mesh_pair_mechanics mesh_pair_ale PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/protocol)
