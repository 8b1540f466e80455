# Solid mechanics of mechanics_fsi_solver: constitutive laws (deal.II tensors only).
add_library(solid_mechanics STATIC material_laws.cc)
target_include_directories(solid_mechanics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
deal_ii_setup_target(solid_mechanics)
