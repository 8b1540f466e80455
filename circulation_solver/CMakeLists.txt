# The 0D model, shared with the tests (and with the coupled participant later).
add_library(circulation_model STATIC
  cavity_coupling.cc
  circulation_parameters.cc
  closed_loop_circulation.cc
  fluid_coupling.cc
)
target_include_directories(circulation_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(circulation_model heart_common)
deal_ii_setup_target(circulation_model)

add_executable(circulation_solver circulation_solver.cc)
target_link_libraries(circulation_solver circulation_model)
deal_ii_setup_target(circulation_solver)
set_target_properties(circulation_solver PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
