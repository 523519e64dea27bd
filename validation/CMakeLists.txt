# Validation against physics: the cases shared by the unit tests (tests/validation) and the report
# program softmanip_validate, which writes docs/validation.md and docs/validation/*.png.
add_library(softmanip_validation_cases STATIC cases.cpp)
target_include_directories(softmanip_validation_cases PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(softmanip_validation_cases PUBLIC softmanip::softmanip)
softmanip_warnings(softmanip_validation_cases)

add_executable(softmanip_validate validate.cpp plot.cpp)
target_link_libraries(softmanip_validate PRIVATE softmanip_validation_cases softmanip::app_solver PkgConfig::CAIRO)
target_compile_definitions(softmanip_validate PRIVATE SOFTMANIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
softmanip_warnings(softmanip_validate)
