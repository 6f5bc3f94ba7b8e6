cmake_minimum_required(VERSION 3.22)
project(formpursuit VERSION 0.1.0 LANGUAGES C CXX)

# formpursuit: design, simulation and certification of a robust cooperative
# formation-pursuit protocol for drone swarms (Gao et al., Drones 2024, 8, 455).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FORMPURSUIT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FORMPURSUIT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FORMPURSUIT_FUZZ "Build the libFuzzer targets of fuzz/ (clang only; scripts/fuzz)" OFF)
# FORMPURSUIT_PYTHON (the pybind11 module, docs/python.md) is declared below, once pybind11 and
# Python have been looked for: ON by default when both are found.

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(SUNDIALS REQUIRED)
find_library(LAPACKE_LIBRARY NAMES lapacke REQUIRED)
find_library(LAPACK_LIBRARY NAMES lapack REQUIRED)
# KLU (SuiteSparse) directly: the GMRES preconditioner (src/block_preconditioner.cpp) and the
# fill benchmark factor with it.
find_library(FORMPURSUIT_KLU_LIBRARY NAMES klu REQUIRED)
find_path(FORMPURSUIT_KLU_INCLUDE_DIR klu.h PATH_SUFFIXES suitesparse REQUIRED)

# Warnings and sanitizers apply to our own targets only (no global flags).
add_library(formpursuit_options INTERFACE)
target_compile_options(formpursuit_options INTERFACE -Wall -Wextra -Werror)
# GCC 12 reports a false -Wrestrict on `"literal" + std::string` at -O2 (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(formpursuit_options INTERFACE -Wno-restrict)
endif()
if(FORMPURSUIT_SANITIZE)
  target_compile_options(formpursuit_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(formpursuit_options INTERFACE -fsanitize=address,undefined)
  # Executables linked without PIE: UBSan's check data (~100 MB in .data for the test binary)
  # then needs no load-time relocations, and each start of a sanitized process (one per
  # test, one per CLI run of the tests) costs ~0.35 s of CPU instead of ~0.9 s.
  target_link_options(formpursuit_options INTERFACE $<$<STREQUAL:$<TARGET_PROPERTY:TYPE>,EXECUTABLE>:-no-pie>)
endif()

# The paper scenario is embedded so that the tool runs without data files.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/data/scenarios/paper-sec4.json FORMPURSUIT_PAPER_SCENARIO)
configure_file(src/model/embedded_scenario.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_scenario.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS data/scenarios/paper-sec4.json)

# The library's layers (docs/architecture.md): one folder each under src/ and include/formpursuit/.
set(FORMPURSUIT_LAYERS core numerics ode model network design certify loop run batch io)
set(FORMPURSUIT_LIB_SOURCES)
foreach(layer IN LISTS FORMPURSUIT_LAYERS)
  file(GLOB layer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${layer}/*.cpp)
  list(APPEND FORMPURSUIT_LIB_SOURCES ${layer_sources})
endforeach()
add_library(formpursuit_lib STATIC ${FORMPURSUIT_LIB_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/embedded_scenario.cpp)
target_include_directories(formpursuit_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Private headers of a layer (src/<layer>/*.hpp) are included as "<layer>/name.hpp".
target_include_directories(formpursuit_lib PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The numerical libraries, shared; the executable links them from static archives instead
# (FORMPURSUIT_STATIC_DEPS, "Start-up" below): the library chooses per consumer.
add_library(formpursuit_deps_shared INTERFACE)
target_link_libraries(formpursuit_deps_shared INTERFACE
  SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixsparse_shared
  SUNDIALS::sunlinsolklu_shared SUNDIALS::sunlinsolspgmr_shared ${FORMPURSUIT_KLU_LIBRARY}
  ${LAPACKE_LIBRARY} ${LAPACK_LIBRARY})
target_link_libraries(formpursuit_lib
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE formpursuit_options
          $<IF:$<BOOL:$<TARGET_PROPERTY:FORMPURSUIT_STATIC_DEPS>>,formpursuit_deps_static,formpursuit_deps_shared>)
target_include_directories(formpursuit_lib PRIVATE ${FORMPURSUIT_KLU_INCLUDE_DIR})
target_link_libraries(formpursuit_lib PUBLIC formpursuit_options)
# -fPIC, so that the Python extension module (a shared object) can link the static library.
# Always on, whether or not the module is built, so that the CLI is one binary for both: the
# golden tests and docs/CHANGES.md record that its output is unchanged by it.
set_target_properties(formpursuit_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)

file(GLOB FORMPURSUIT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.cpp)
add_executable(formpursuit ${FORMPURSUIT_CLI_SOURCES})
target_link_libraries(formpursuit PRIVATE formpursuit_lib CLI11::CLI11 formpursuit_options)
# dlopen of the MPI module (batch/launcher.cpp); in libc itself since glibc 2.34.
target_link_libraries(formpursuit_lib PRIVATE ${CMAKE_DL_LIBS})
# Optional MPI: `mpirun -n P formpursuit montecarlo ...` splits the samples (points) across
# ranks. Only the module libformpursuit_mpi.so (src/mpi/) links OpenMPI; the library loads it
# with dlopen when a launcher started the process (formpursuit/batch/launcher.hpp), so a plain
# run maps none of MPI's libraries. It is built next to the executable (and copied next to the
# Python module, python/CMakeLists.txt), where the library looks for it.
find_package(MPI COMPONENTS C)
if(MPI_C_FOUND)
  add_library(formpursuit_mpi MODULE src/mpi/mpi_transport.cpp)
  set_target_properties(formpursuit_mpi PROPERTIES PREFIX "lib" OUTPUT_NAME formpursuit_mpi
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR} CXX_VISIBILITY_PRESET hidden)
  target_include_directories(formpursuit_mpi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(formpursuit_mpi PRIVATE MPI::MPI_C formpursuit_options)
  # The C API only: without these, <mpi.h> in C++ pulls in the deprecated C++ bindings
  # (libmpi_cxx), which MPI::MPI_C does not link.
  target_compile_definitions(formpursuit_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  add_dependencies(formpursuit formpursuit_mpi)  # `--target formpursuit` builds what mpirun needs
endif()

include(cmake/static_deps.cmake)  # FORMPURSUIT_STATIC_DEPS: the executable's static archives

# ---- Build time: precompiled headers and unity batches (scripts/test, docs/building.md) -----
# Eigen, GoogleTest and CLI11 take 1-3 s of parsing in every translation unit that includes
# them; a precompiled header per target parses them once (measured: ~2.2 s of CPU less per
# Eigen-heavy library file in Release, 13 %). Off by default: ccache runs every compile that
# uses a GCC precompiled header uncached. scripts/test (no cache, a clean clone) turns it on.
option(FORMPURSUIT_PCH "Precompiled headers for Eigen, GoogleTest and CLI11 (see above)" OFF)
# No source defines a macro before its includes (Eigen's configuration macros included), so
# including these first changes nothing but the time.
set(FORMPURSUIT_PCH_HEADERS <algorithm> <cmath> <functional> <map> <memory> <optional> <sstream>
    <stdexcept> <string> <vector> <Eigen/Dense>)
if(FORMPURSUIT_PCH)
  target_precompile_headers(formpursuit_lib PRIVATE ${FORMPURSUIT_PCH_HEADERS} <Eigen/Eigenvalues> <Eigen/SparseCore>)
  target_precompile_headers(formpursuit PRIVATE ${FORMPURSUIT_PCH_HEADERS} <CLI/CLI.hpp>)
endif()
# Unity batches: CMake compiles FORMPURSUIT_UNITY_BATCH sources of the library (and of the test
# binary, tests/CMakeLists.txt) as one translation unit, so the Eigen templates they share
# (dense products, the eigen-solvers, the LU and QR decompositions) are instantiated and
# optimised once per batch instead of once per file. Each source file stays its own
# anonymous namespace only outside a unity build: two files of a batch must not define the same
# internal name (rename one, or give the file SKIP_UNITY_BUILD_INCLUSION). The CLI is not
# batched (its files share option-table names; CLI11 is in its precompiled header). Off by
# default (one changed file recompiles its whole batch); scripts/test turns it on.
option(FORMPURSUIT_UNITY "Unity batches for the library and the test binary (see above)" OFF)
set(FORMPURSUIT_UNITY_BATCH 8 CACHE STRING "Sources per unity batch (FORMPURSUIT_UNITY)")
if(FORMPURSUIT_UNITY)
  set_target_properties(formpursuit_lib PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${FORMPURSUIT_UNITY_BATCH})
endif()
# With either, GCC 12 at -O2/-O3 inlines differently and reports the false positives of the
# `"literal" + std::string` family (GCC bug 105329, as -Wrestrict above) as -Wstringop-overflow
# (src/batch/montecarlo.cpp) and -Warray-bounds (src/run/simulation.cpp vec3,
# src/io/robust_report.cpp): off in these builds only. The default build keeps both warnings, and
# AddressSanitizer (build-asan, -O0, where GCC does not run these checks) checks every access.
if((FORMPURSUIT_PCH OR FORMPURSUIT_UNITY) AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU"
   AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(formpursuit_options INTERFACE -Wno-stringop-overflow -Wno-array-bounds)
endif()
# ---- end of build time --------------------------------------------------------------------

if(FORMPURSUIT_FUZZ)
  add_subdirectory(fuzz)
endif()


if(FORMPURSUIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The Python package (python/, docs/python.md; after enable_testing, for its pytest test): the pybind11 module formpursuit._core, built
# into build/python/formpursuit/ beside the pure-Python layer; `export PYTHONPATH=build/python`.
# Debian's interpreter, where Debian's python3-numpy, -pytest, -pandas and -matplotlib are
# (a pyenv or virtualenv python3 first on PATH would have none of them); -DPython3_EXECUTABLE=
# chooses another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
find_package(pybind11 CONFIG QUIET)
if(Python3_FOUND AND pybind11_FOUND)
  set(FORMPURSUIT_PYTHON_DEFAULT ON)
else()
  set(FORMPURSUIT_PYTHON_DEFAULT OFF)
endif()
option(FORMPURSUIT_PYTHON "Build the Python package formpursuit (pybind11) into build/python" ${FORMPURSUIT_PYTHON_DEFAULT})
if(FORMPURSUIT_PYTHON)
  add_subdirectory(python)
endif()

# Google Benchmark target bench/formpursuit_bench (docs/performance.md), on when found.
find_package(benchmark QUIET)
option(FORMPURSUIT_BUILD_BENCH "Build the Google Benchmark target formpursuit_bench" ${benchmark_FOUND})
if(FORMPURSUIT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
