find_package(CLI11 REQUIRED)
add_executable(softmanip_cli
  main.cpp
  options.cpp
  json_io.cpp
  commands.cpp
  ik_commands.cpp
  fields_io.cpp
  resources.cpp
)
set_target_properties(softmanip_cli PROPERTIES OUTPUT_NAME softmanip)
target_link_libraries(softmanip_cli PRIVATE softmanip::softmanip softmanip::app_solver CLI11::CLI11)
# src/core/json_tree.hpp: JSON trees that free without allocating (out of memory stays status 4)
target_include_directories(softmanip_cli PRIVATE ${PROJECT_SOURCE_DIR}/src)
softmanip_warnings(softmanip_cli)
target_compile_definitions(softmanip_cli PRIVATE SOFTMANIP_VERSION="${PROJECT_VERSION}")
