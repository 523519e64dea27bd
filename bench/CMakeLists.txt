# Benchmarks and measurements; not part of the test suite (scripts/bench.sh runs them).
add_executable(softmanip_definiteness definiteness.cpp)
target_link_libraries(softmanip_definiteness PRIVATE softmanip::softmanip softmanip::app_solver)

# The suite (Google Benchmark, Debian's libbenchmark-dev) behind docs/performance.md.
find_package(TBB REQUIRED)
add_executable(softmanip_bench bench_softmanip.cpp)
target_link_libraries(softmanip_bench PRIVATE softmanip::softmanip softmanip::app_solver benchmark::benchmark TBB::tbb)

# softmanip's side of the FEniCSx comparison (bench/fenics_compare.py).
add_executable(softmanip_fenics_driver fenics_driver.cpp)
target_link_libraries(softmanip_fenics_driver PRIVATE softmanip::softmanip softmanip::app_solver)

# The log-log plot of docs/performance/scaling.png, from the suite's JSON output.
add_executable(softmanip_plot_scaling plot_scaling.cpp)
target_link_libraries(softmanip_plot_scaling PRIVATE nlohmann_json::nlohmann_json PkgConfig::CAIRO)
foreach(t softmanip_definiteness softmanip_bench softmanip_fenics_driver softmanip_plot_scaling)
  softmanip_warnings(${t})
endforeach()
