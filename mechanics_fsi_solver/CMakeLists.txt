# mechanics_fsi_solver: one library per field block (solid/, fluid/) and their coupling (fsi/) on the shared system
# (common/: the cell matrix, Newton, the displacement solver), and the program with its couplings.

add_library(solid_mechanics STATIC
  solid/cavity_response.cc
  solid/ep_link.cc
  solid/longitudinal_shortening.cc
  solid/material_laws.cc
  solid/reference_cells.cc
  solid/solid_driver.cc
  solid/solid_mechanics.cc
  solid/unloaded_case.cc
)
target_include_directories(solid_mechanics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/solid)
target_link_libraries(solid_mechanics heart_system)
deal_ii_setup_target(solid_mechanics)


# The fluid's element terms: plain C++ (unit-tested without a mesh).
add_library(fluid_element STATIC fluid/vms_les_element.cc)
target_include_directories(fluid_element PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fluid)
target_compile_features(fluid_element PUBLIC cxx_std_17)

# The RIIS valves' resistive law and opening coefficient: plain C++ too.
add_library(fluid_valves STATIC fluid/riis_valve.cc fluid/valve_kinematics.cc)
target_include_directories(fluid_valves PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fluid)
target_link_libraries(fluid_valves PUBLIC heart_mesh)

add_library(fluid_dynamics STATIC
  fluid/circulation_flow_link.cc
  fluid/flow_driver.cc
  fluid/fluid_dynamics.cc
  fluid/fluid_linear_solver.cc
  fluid/fluid_parameters.cc
  fluid/left_heart_beats.cc
  fluid/riis_valves.cc
  fluid/valve_parameters.cc
  fluid/womersley_flow.cc
)
target_include_directories(fluid_dynamics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fluid)
target_link_libraries(fluid_dynamics heart_system fluid_element fluid_valves)
deal_ii_setup_target(fluid_dynamics)

# The monolithic FSI: both blocks in one system, its preconditioner, the link to ale_solver.
add_library(fsi STATIC
  fsi/ale_link.cc
  fsi/fsi_driver.cc
  fsi/fsi_interface.cc
  fsi/fsi_linear_solver.cc
  fsi/fsi_parameters.cc
  fsi/fsi_system.cc
)
target_include_directories(fsi PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fsi)
target_link_libraries(fsi solid_mechanics fluid_dynamics)
deal_ii_setup_target(fsi)

add_executable(mechanics_fsi_solver mechanics_fsi_solver.cc cavity_link.cc)
target_link_libraries(mechanics_fsi_solver fsi solid_mechanics fluid_dynamics)
deal_ii_setup_target(mechanics_fsi_solver)
set_target_properties(mechanics_fsi_solver PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
