# ale_solver: the lifting laws (unit-tested on one cell), the lifting block, its driver and the
# stress test's comparison of liftings, the program.
add_library(lifting_laws STATIC lifting_laws.cc)
target_include_directories(lifting_laws PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
deal_ii_setup_target(lifting_laws)

add_library(mesh_lifting STATIC ale_parameters.cc lifting_driver.cc lifting_study.cc mechanics_link.cc
            mesh_lifting.cc)
target_link_libraries(mesh_lifting lifting_laws heart_system)
deal_ii_setup_target(mesh_lifting)

add_executable(ale_solver ale_solver.cc)
target_link_libraries(ale_solver mesh_lifting)
deal_ii_setup_target(ale_solver)
set_target_properties(ale_solver PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
