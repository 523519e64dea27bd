# Benchmarks (Google Benchmark); not part of the test suite.
