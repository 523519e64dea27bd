find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per area, mirroring src/. Each registers its tests with ctest.
function(softmanip_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE softmanip::softmanip GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE SOFTMANIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  softmanip_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

softmanip_test(test_core core/test_mesh_model.cpp core/test_scene.cpp core/test_scene_scales.cpp core/test_mesh_io.cpp
               core/test_msh_corpus.cpp core/test_selections.cpp core/test_validate.cpp)
# The mesh tests write their MSH 2.2 / 4.1, ASCII / binary fixtures through Gmsh itself, and compare
# softmanip's reader with Gmsh's on them; the corrupted-file corpus uses the MSH fuzzer's check.
target_include_directories(test_core SYSTEM PRIVATE ${GMSH_INCLUDE_DIR})
target_include_directories(test_core PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
target_link_libraries(test_core PRIVATE ${GMSH_LIBRARY})
softmanip_test(test_energy energy/test_energy.cpp energy/test_materials.cpp energy/test_fields.cpp
  energy/test_material_conformance.cpp energy/test_regions.cpp)
softmanip_test(test_solve solve/test_newton.cpp solve/test_dynamics.cpp solve/test_linear_solver.cpp
               solve/test_exact_pins.cpp solve/test_convergence_scale.cpp solve/test_newton_progress.cpp
               solve/test_continuation.cpp solve/test_scene_controls.cpp)
target_link_libraries(test_solve PRIVATE softmanip_cholmod ${CMAKE_DL_LIBS}) # the kernels against cholmod_solve
softmanip_test(test_render render/test_render.cpp)
target_link_libraries(test_render PRIVATE PkgConfig::CAIRO) # the test loads PNGs back

# The command-line tool, run as a user would: exit codes, files written (or not), messages.
if(TARGET softmanip_cli)
  softmanip_test(test_cli cli/test_cli.cpp cli/test_cli_resources.cpp cli/test_cli_outputs.cpp
                 cli/test_cli_msh.cpp)
  target_compile_definitions(test_cli PRIVATE SOFTMANIP_CLI="$<TARGET_FILE:softmanip_cli>"
                                              SOFTMANIP_TEST_VERSION="${PROJECT_VERSION}")
  add_dependencies(test_cli softmanip_cli)
  # The VTU / PVD outputs read back by meshio and VTK (Debian's python3-meshio, python3-vtk9,
  # python3-pytest; the system interpreter, which has them).
  add_test(NAME cli_vtk_readers
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_vtk_readers.py)
  set_tests_properties(cli_vtk_readers PROPERTIES LABELS cli TIMEOUT 300
    ENVIRONMENT "SOFTMANIP_CLI=$<TARGET_FILE:softmanip_cli>")
  # Bitwise-identical outputs across runs and --threads counts (docs/reliability.md).
  # The number writer of the JSON outputs (src/io/json_writer.cpp), through the CLI's header.
  softmanip_test(test_json_numbers cli/test_json_numbers.cpp)
  target_include_directories(test_json_numbers PRIVATE ${PROJECT_SOURCE_DIR}/apps/cli)

  softmanip_test(test_determinism cli/test_determinism.cpp)
  target_compile_definitions(test_determinism PRIVATE SOFTMANIP_CLI="$<TARGET_FILE:softmanip_cli>")
  add_dependencies(test_determinism softmanip_cli)
endif()
softmanip_test(test_ik ik/test_ik.cpp ik/test_live_ik.cpp)
# The fuzzers' checks (fuzz/checks.hpp) replayed on the inputs they found and on the example scenes.
softmanip_test(test_regressions regressions/test_regressions.cpp)
target_include_directories(test_regressions PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
softmanip_test(test_actuators actuators/test_actuators.cpp actuators/test_actuator_conformance.cpp
  actuators/test_force_actuator.cpp)

# The interactive viewer (apps/viewer): its logic without a window (label viewer), and GUI tests
# that drive the real program under their own Xvfb with xdotool (label gui; see tests/gui/gui_test.py).
if(TARGET softmanip_viewer)
  add_executable(test_viewer_logic gui/test_viewer_logic.cpp)
  target_link_libraries(test_viewer_logic PRIVATE softmanip_viewer_logic GTest::gtest_main)
  softmanip_warnings(test_viewer_logic)
  gtest_discover_tests(test_viewer_logic DISCOVERY_TIMEOUT 60 PROPERTIES LABELS viewer)

  add_executable(viewer_png_stats gui/png_stats.cpp)
  target_include_directories(viewer_png_stats PRIVATE ${PROJECT_SOURCE_DIR}/include) # the public palette header
  target_link_libraries(viewer_png_stats PRIVATE PkgConfig::CAIRO)
  softmanip_warnings(viewer_png_stats)

  # --help (no window) describes what the viewer shows now: any scene, with cables and cavities.
  add_test(NAME viewer_help COMMAND softmanip_viewer --help)
  set_tests_properties(viewer_help PROPERTIES LABELS viewer
    PASS_REGULAR_EXPRESSION "any softmanip scene.*cables.*cavities.*Simulate mode.*manipulate mode"
    FAIL_REGULAR_EXPRESSION "neo-Hookean bar held by rigid handles")

  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  foreach(case translate rotate manipulate screenshot legend hidpi)
    add_test(NAME gui_${case}
      COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/gui/gui_test.py
        --viewer $<TARGET_FILE:softmanip_viewer> --png-stats $<TARGET_FILE:viewer_png_stats>
        --work-dir ${CMAKE_CURRENT_BINARY_DIR}/gui/${case} ${case})
    set_tests_properties(gui_${case} PROPERTIES LABELS gui TIMEOUT 90)
  endforeach()
endif()
softmanip_test(test_parallel solve/test_parallel.cpp)

# The library inside a multithreaded program: std::thread, TBB and the caller's OpenMP team (only
# these tests are compiled with OpenMP), without and with the applications' settings (app_solver).
find_package(OpenMP REQUIRED COMPONENTS CXX)
softmanip_test(test_embedding solve/test_embedding.cpp)
target_link_libraries(test_embedding PRIVATE OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS})
softmanip_test(test_embedding_app_solver solve/test_embedding.cpp)
target_link_libraries(test_embedding_app_solver PRIVATE softmanip::app_solver OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS})
target_compile_definitions(test_embedding_app_solver PRIVATE SOFTMANIP_TEST_APP_SOLVER=1)
softmanip_test(test_mesh_openmp core/test_mesh_openmp.cpp)
target_link_libraries(test_mesh_openmp PRIVATE OpenMP::OpenMP_CXX)

# Validation against physics (the fast cases; validation/ holds the shared case code and the report program).
softmanip_test(test_validation validation/test_validation.cpp)
target_link_libraries(test_validation PRIVATE softmanip_validation_cases)

# The Python module (python/, tests/python): pytest on the built package, with the CLI for the
# agreement tests. pytest exits non-zero when a test fails and with 5 when it collects none, and
# ctest counts any non-zero exit as a failure. Without the module the suite fails here instead of
# passing with no Python test run.
if(TARGET softmanip_python AND TARGET softmanip_cli)
  add_test(NAME python_pytest
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set(_python_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SOFTMANIP_CLI=$<TARGET_FILE:softmanip_cli>;MPLBACKEND=Agg;SOFTMANIP_OUT=${CMAKE_CURRENT_BINARY_DIR}/python-out")
  if(SOFTMANIP_SANITIZE MATCHES "address")
    # The extension under ASan inside an uninstrumented CPython: the ASan runtime must be loaded
    # first (LD_PRELOAD). Leak checking is off for this test only: CPython does not free its heap at
    # exit, so every interpreter and numpy allocation would be reported; the C++ tests check the
    # same library code for leaks. Memory errors and UBSan reports still fail it.
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE _libasan OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND _python_env "LD_PRELOAD=${_libasan}"
         "ASAN_OPTIONS=detect_leaks=0:strict_string_checks=1:detect_stack_use_after_return=1")
  endif()
  set_tests_properties(python_pytest PROPERTIES LABELS python TIMEOUT 900 ENVIRONMENT "${_python_env}")
else()
  add_test(NAME python_module_missing
    COMMAND sh -c "echo 'the Python module or the CLI was not built (SOFTMANIP_BUILD_PYTHON=OFF: pybind11-dev or python3-dev missing? run scripts/setup.sh)'; exit 1")
endif()

# The iteration counts, objective values and controls that README.md and docs/*.md quote, run
# again and compared with the text (scripts/doc_figures.py): a figure that drifts fails here. The
# figures are the Release build's, so the Debug and sanitizer builds of CI do not run it.
if(TARGET softmanip_cli AND CMAKE_BUILD_TYPE STREQUAL "Release")
  add_test(NAME doc_figures
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/doc_figures.py --check
            --cli $<TARGET_FILE:softmanip_cli>)
  set_tests_properties(doc_figures PROPERTIES TIMEOUT 300)
endif()
