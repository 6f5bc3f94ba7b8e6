# Google Benchmark target: build/bench/formpursuit_bench (docs/performance.md).
add_executable(formpursuit_bench formpursuit_bench.cpp)
target_link_libraries(formpursuit_bench PRIVATE formpursuit_lib benchmark::benchmark formpursuit_options)
# BM_KluFill calls KLU (SuiteSparse) directly to read the factor sizes.
target_include_directories(formpursuit_bench PRIVATE ${FORMPURSUIT_KLU_INCLUDE_DIR})
target_link_libraries(formpursuit_bench PRIVATE ${FORMPURSUIT_KLU_LIBRARY})
# formpursuit_scale: one large generated swarm in memory, lean (docs/performance.md section 15).
add_executable(formpursuit_scale scale_run.cpp)
target_link_libraries(formpursuit_scale PRIVATE formpursuit_lib formpursuit_options)
