# Google Benchmark target: build/bench/formpursuit_bench (docs/performance.md).
add_executable(formpursuit_bench formpursuit_bench.cpp)
target_link_libraries(formpursuit_bench PRIVATE formpursuit_lib benchmark::benchmark formpursuit_options)
