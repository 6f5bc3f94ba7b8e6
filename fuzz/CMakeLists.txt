# Fuzz targets (scripts/fuzz configures a clang build with FORMPURSUIT_FUZZ=ON). Each target
# compiles only the library sources it exercises, with coverage instrumentation, ASan and UBSan.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FORMPURSUIT_FUZZ needs clang (libFuzzer): configure with CXX=clang++-14")
endif()
set(FORMPURSUIT_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)

add_executable(scenario_fuzzer scenario_fuzzer.cpp
  ${PROJECT_SOURCE_DIR}/src/model/scenario.cpp ${PROJECT_SOURCE_DIR}/src/model/ranges.cpp
  ${PROJECT_SOURCE_DIR}/src/core/format.cpp
  ${PROJECT_BINARY_DIR}/embedded_scenario.cpp)
target_include_directories(scenario_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(scenario_fuzzer PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_options(scenario_fuzzer PRIVATE ${FORMPURSUIT_FUZZ_FLAGS} -Wall -Wextra -Werror)
target_link_options(scenario_fuzzer PRIVATE ${FORMPURSUIT_FUZZ_FLAGS})

# The --resume reader: only its own component and the formatter it splits rows with.
add_executable(resume_fuzzer resume_fuzzer.cpp
  ${PROJECT_SOURCE_DIR}/src/batch/resume_file.cpp ${PROJECT_SOURCE_DIR}/src/core/format.cpp)
target_include_directories(resume_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_compile_options(resume_fuzzer PRIVATE ${FORMPURSUIT_FUZZ_FLAGS} -Wall -Wextra -Werror)
target_link_options(resume_fuzzer PRIVATE ${FORMPURSUIT_FUZZ_FLAGS})
