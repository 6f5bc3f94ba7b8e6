find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB FORMPURSUIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(APPEND FORMPURSUIT_TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_util.cpp)
# The layer order for tests/layering_test.cpp, comma separated (a ; would end the shell word).
string(REPLACE ";" "," FORMPURSUIT_LAYER_LIST "${FORMPURSUIT_LAYERS}")
add_executable(formpursuit_tests ${FORMPURSUIT_TEST_SOURCES})
target_link_libraries(formpursuit_tests PRIVATE formpursuit_lib GTest::gtest_main formpursuit_options)
# gmres_test reaches the private preconditioner, which includes klu.h.
target_include_directories(formpursuit_tests PRIVATE ${FORMPURSUIT_KLU_INCLUDE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(formpursuit_tests PRIVATE
  FORMPURSUIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FORMPURSUIT_LAYERS="${FORMPURSUIT_LAYER_LIST}"
  FORMPURSUIT_BINARY="$<TARGET_FILE:formpursuit>")
# The tests run the CLI binary. Under Ninja only the link waits for it, so the test binary's
# objects compile alongside the library's and the CLI's (scripts/test, docs/building.md); Make's
# generator has no such file dependency across targets and orders the whole target instead.
if(CMAKE_GENERATOR MATCHES "Ninja")
  set_property(TARGET formpursuit_tests APPEND PROPERTY LINK_DEPENDS $<TARGET_FILE:formpursuit>)
else()
  add_dependencies(formpursuit_tests formpursuit)
endif()
if(FORMPURSUIT_PCH)
  target_precompile_headers(formpursuit_tests PRIVATE ${FORMPURSUIT_PCH_HEADERS} <gtest/gtest.h> <Eigen/Eigenvalues>)
endif()
if(FORMPURSUIT_UNITY)
  set_target_properties(formpursuit_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${FORMPURSUIT_UNITY_BATCH})
endif()
if(NOT FORMPURSUIT_SANITIZE)
  # One ctest test per GoogleTest test. A per-test timeout turns a hang into a failure with a
  # name, instead of a CI run that never ends.
  gtest_discover_tests(formpursuit_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600)
else()
  # Under the sanitizers every process start costs CPU (shadow memory, the instrumented
  # globals): one process per test was ~5 minutes of the CI's ASan phase for starting alone.
  # GoogleTest's own sharding runs every test, in FORMPURSUIT_TEST_SHARDS processes that ctest
  # runs in parallel; a failure names its test in the shard's output.
  set(FORMPURSUIT_TEST_SHARDS 8 CACHE STRING "Processes the sanitized test suite is split into")
  math(EXPR last_shard "${FORMPURSUIT_TEST_SHARDS} - 1")
  foreach(shard RANGE ${last_shard})
    add_test(NAME formpursuit_tests_shard_${shard} COMMAND formpursuit_tests)
    set_tests_properties(formpursuit_tests_shard_${shard} PROPERTIES TIMEOUT 1800
      ENVIRONMENT "GTEST_TOTAL_SHARDS=${FORMPURSUIT_TEST_SHARDS};GTEST_SHARD_INDEX=${shard}")
  endforeach()
endif()

# The paper's Section-4 numbers: reruns studies/paper-sec4 without figures and checks SUMMARY.md
# and the numbers README.md and the docs quote against the runs (bash + python3, no test binary).
# Release build only: the runs' numbers are the same under the sanitizers, which would only
# multiply the time of some twenty full simulations (the GoogleTest suite covers them there).
if(NOT FORMPURSUIT_SANITIZE)
  add_test(NAME paper_summary
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/paper_summary_test.sh $<TARGET_FILE:formpursuit> ${PROJECT_SOURCE_DIR})
  set_tests_properties(paper_summary PROPERTIES TIMEOUT 300)
endif()

# FORMPURSUIT_STATIC_DEPS (cmake/static_deps.cmake): the executable needs none of the shared
# libraries whose archives it links (the MPI tests above run it under mpirun, with the module).
if(FORMPURSUIT_STATIC_DEPS)
  add_test(NAME static_deps
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/static_deps_test.sh $<TARGET_FILE:formpursuit> ${FORMPURSUIT_STATIC_REPLACED})
endif()
