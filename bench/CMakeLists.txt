# Benchmarks and measurements; not part of the test suite.
add_executable(softmanip_definiteness definiteness.cpp)
target_link_libraries(softmanip_definiteness PRIVATE softmanip::softmanip)
