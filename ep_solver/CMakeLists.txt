# The ionic models of ep_solver and their single-cell driver: plain C++17 without deal.II, so
# that the cell models build, run and are tested on their own.
add_library(ionic_models STATIC
  ionic_model.cc
  single_cell.cc
  ten_tusscher_panfilov_2006.cc
)
target_include_directories(ionic_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(ionic_models PUBLIC cxx_std_17)
# The node loops are the hot spot of ep_solver: -O3 on top of the build type's flags, and no
# errno from libm (never read), so that the compiler may treat exp and log as pure functions.
set(IONIC_MODELS_OPTIMISATION
  $<$<NOT:$<CONFIG:Debug>>:-O3>
  $<$<NOT:$<CONFIG:Debug>>:-fno-math-errno>)
target_compile_options(ionic_models PRIVATE ${IONIC_MODELS_OPTIMISATION})

# ns per node per step of the node loops: build/bin/ionic_benchmark [model [nodes [steps]]]
add_executable(ionic_benchmark ionic_benchmark.cc)
target_link_libraries(ionic_benchmark ionic_models)
target_compile_options(ionic_benchmark PRIVATE ${IONIC_MODELS_OPTIMISATION})
set_target_properties(ionic_benchmark PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Force generation (RDQ20-MF), its single-sarcomere driver and the 0D prepacing of the cell
# models: plain C++17 as well.
add_library(activation_models STATIC
  rdq20_mean_field.cc
  single_sarcomere.cc
  prepacing.cc
)
target_include_directories(activation_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(activation_models PUBLIC ionic_models)
target_compile_features(activation_models PUBLIC cxx_std_17)
target_compile_options(activation_models PRIVATE ${IONIC_MODELS_OPTIMISATION})

# The monodomain and the tissue-level force generation (deal.II), and the ep_solver program.
add_library(monodomain STATIC monodomain.cc force_generation.cc)
target_include_directories(monodomain PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(monodomain ionic_models activation_models heart_system)
deal_ii_setup_target(monodomain)

add_executable(ep_solver ep_solver.cc single_sarcomere_scene.cc mechanics_link.cc)
target_link_libraries(ep_solver monodomain)
deal_ii_setup_target(ep_solver)
set_target_properties(ep_solver PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
