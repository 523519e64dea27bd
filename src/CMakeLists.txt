# Core library: no GUI dependency. Source lists are explicit.
add_library(softmanip
  core/mesh.cpp
  core/scene.cpp
  core/scene_json.cpp
  core/model.cpp
  core/memory.cpp
  energy/material.cpp
  energy/neo_hookean.cpp
  energy/stvk.cpp
  energy/triangle.cpp
  energy/assembly.cpp
  solve/cholmod_solver.cpp
  solve/sparse_kernels.cpp
  solve/ordering.cpp
  solve/newton.cpp
  solve/dynamics.cpp
  solve/derivative_check.cpp
  ik/objective.cpp
  ik/sensitivity.cpp
  ik/optimizers.cpp
  render/render.cpp
)
add_library(softmanip::softmanip ALIAS softmanip)
target_include_directories(softmanip
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(TBB REQUIRED) # parallel assembly (Debian's libtbb-dev)
target_link_libraries(softmanip
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json TBB::tbb
  PRIVATE softmanip_cholmod PkgConfig::CAIRO ${CMAKE_DL_LIBS})
target_compile_options(softmanip PRIVATE -Wall -Wextra)
