find_package(benchmark REQUIRED)

add_executable(hyservo_bench bench_main.cpp bench_montecarlo.cpp)
target_link_libraries(hyservo_bench PRIVATE hyservo::hyservo benchmark::benchmark hyservo_warnings)
target_compile_definitions(hyservo_bench PRIVATE HYSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(HYSERVO_BUILD_TESTS)
  # The benchmarks are examples too: each runs once, briefly, in the test suite (no timing is
  # checked there; the targets are read off the benchmark's own output, bench/README.md).
  add_test(NAME benchmarks_smoke COMMAND hyservo_bench --benchmark_min_time=0.001
                                         --benchmark_filter=-Batch)
  set_tests_properties(benchmarks_smoke PROPERTIES TIMEOUT 900)
endif()
