# Core library: no GUI dependency. Source lists are explicit.
add_library(softmanip
  core/mesh.cpp
  core/scene.cpp
  core/scene_json.cpp
  core/model.cpp
  io/gmsh_io.cpp
  io/msh_reader.cpp
  io/writers.cpp
  io/json_writer.cpp
  io/json_results.cpp
  io/vtk_writer.cpp
  core/memory.cpp
  core/memory_estimate.cpp
  core/scene_scales.cpp
  core/material_info.cpp
  core/validate.cpp
  energy/material.cpp
  energy/neo_hookean.cpp
  energy/stvk.cpp
  energy/mooney_rivlin.cpp
  energy/triangle.cpp
  energy/assembly.cpp
  energy/fields.cpp
  actuators/controls.cpp
  actuators/handles.cpp
  actuators/cable.cpp
  actuators/cavity.cpp
  actuators/force.cpp
  actuators/registry.cpp
  solve/cholmod_solver.cpp
  solve/sparse_kernels.cpp
  solve/ordering.cpp
  solve/newton.cpp
  solve/dynamics.cpp
  solve/derivative_check.cpp
  ik/objective.cpp
  ik/sensitivity.cpp
  ik/optimizers.cpp
  ik/box_steps.cpp
  ik/live_ik.cpp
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
# Gmsh (Debian's libgmsh-dev) meshes outlines (io/gmsh_io.cpp; .msh files are read by softmanip's own
# io/msh_reader.cpp, so that no file can crash the process inside Gmsh's reader); it ships no
# CMake config, so it is found by hand. Only its C API's declarations are compiled in: libgmsh
# (GUI-free use, never its windows) is opened with dlopen when a mesh needs it, since linking it
# would add ~0.1 s of start-up to every program. GMSH_LIBRARY is for tests that write fixtures.
find_path(GMSH_INCLUDE_DIR gmshc.h REQUIRED)
find_library(GMSH_LIBRARY gmsh REQUIRED)
target_include_directories(softmanip SYSTEM PRIVATE ${GMSH_INCLUDE_DIR})
softmanip_warnings(softmanip)

# The applications' process-wide solver settings (include/softmanip/solve/app_solver.hpp): the BLAS's
# threads and CHOLMOD's OpenMP regions run serially (this target defines GOMP_parallel,
# omp_get_num_threads and omp_get_thread_num, exported from the executable so that libcholmod binds
# to them). Linked by the CLI, the viewer, the
# benchmarks and the validation report; never part of softmanip, which sets nothing process-wide.
add_library(softmanip_app_solver STATIC solve/app_solver.cpp)
add_library(softmanip::app_solver ALIAS softmanip_app_solver)
target_link_libraries(softmanip_app_solver PUBLIC softmanip::softmanip PRIVATE ${CMAKE_DL_LIBS})
target_link_options(softmanip_app_solver INTERFACE "LINKER:--export-dynamic-symbol=GOMP_parallel"
  "LINKER:--export-dynamic-symbol=omp_get_num_threads" "LINKER:--export-dynamic-symbol=omp_get_thread_num")
softmanip_warnings(softmanip_app_solver)
