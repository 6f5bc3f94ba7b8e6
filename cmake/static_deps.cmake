# ---- Start-up: the executable's numerical libraries from static archives (issue 15 item 3) ----
# Included by CMakeLists.txt once formpursuit_lib, formpursuit_deps_shared and the executable
# exist. Each start of the dynamically linked executable made the loader map, relocate and
# initialise 19 shared libraries (SUNDIALS, KLU and SuiteSparse, LAPACKE, LAPACK, BLAS, tmglib,
# gfortran, quadmath, libstdc++, libgcc_s): most of `formpursuit --version`'s CPU time
# (docs/performance.md, section 12). With FORMPURSUIT_STATIC_DEPS the executable links the
# archives Debian ships instead, and libstdc++ and libgcc statically; only libc, libm and the
# loader stay shared. The library formpursuit_lib chooses per consumer (its link interface reads
# the consumer's FORMPURSUIT_STATIC_DEPS property), so the test binary, the benchmark and the
# Python module link the shared libraries exactly as before.
#
# On by default for a Release tree without the sanitizers; off for every other build type (the
# ASan+UBSan tree of scripts/test is Debug: AddressSanitizer and a static libstdc++ do not mix,
# and that tree stays as it was). Any archive that is missing falls back to its shared library,
# group by group, with a configure message: the executable then works as before, only its
# start-up is not cut.
#
# BLAS and LAPACK: the archives searched first are the reference implementation's own
# (/usr/lib/<arch>/blas/libblas.a, /usr/lib/<arch>/lapack/liblapack.a, from Debian's
# libblas-dev and liblapack-dev), not the update-alternatives link libblas.a, which may name
# OpenBLAS's on another machine. The static executable therefore computes with the reference
# BLAS and LAPACK wherever it is built, as the shared executable does on a machine whose
# alternatives choose the reference libraries (this project's machines: the only alternative).

string(TOUPPER "${CMAKE_BUILD_TYPE}" formpursuit_build_type)
if(formpursuit_build_type STREQUAL "RELEASE" AND NOT FORMPURSUIT_SANITIZE)
  set(FORMPURSUIT_STATIC_DEPS_DEFAULT ON)
else()
  set(FORMPURSUIT_STATIC_DEPS_DEFAULT OFF)
endif()
option(FORMPURSUIT_STATIC_DEPS
  "Link the formpursuit executable against static SUNDIALS, KLU, LAPACK, BLAS, gfortran and libstdc++ (Release default)"
  ${FORMPURSUIT_STATIC_DEPS_DEFAULT})
if(FORMPURSUIT_STATIC_DEPS AND FORMPURSUIT_SANITIZE)
  message(STATUS "FORMPURSUIT_STATIC_DEPS: off under FORMPURSUIT_SANITIZE (ASan and a static libstdc++ do not mix)")
  set(FORMPURSUIT_STATIC_DEPS OFF)
endif()

add_library(formpursuit_deps_static INTERFACE)

if(FORMPURSUIT_STATIC_DEPS)
  set(formpursuit_arch_lib /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE})

  # Finds the archive lib<name>.a into FORMPURSUIT_STATIC_<NAME> (the cache variable, so
  # -DFORMPURSUIT_STATIC_<NAME>=path chooses another, and a path that does not exist, e.g.
  # -DFORMPURSUIT_STATIC_BLAS=none, keeps that archive's group shared); `first` is a folder
  # searched first.
  function(formpursuit_find_archive name first)
    string(TOUPPER ${name} upper)
    if(first)
      find_library(FORMPURSUIT_STATIC_${upper} NAMES lib${name}.a PATHS ${first} NO_DEFAULT_PATH)
    endif()
    find_library(FORMPURSUIT_STATIC_${upper} NAMES lib${name}.a)
  endfunction()
  # The compiler's own runtime archives (libgfortran.a, libquadmath.a) live in GCC's folder,
  # which find_library does not search: ask the compiler, which answers the bare name when it
  # has no such file.
  function(formpursuit_find_runtime_archive name)
    string(TOUPPER ${name} upper)
    if(NOT FORMPURSUIT_STATIC_${upper})
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=lib${name}.a
        OUTPUT_VARIABLE path OUTPUT_STRIP_TRAILING_WHITESPACE)
      if(IS_ABSOLUTE "${path}" AND EXISTS "${path}")
        set(FORMPURSUIT_STATIC_${upper} "${path}" CACHE FILEPATH "Static archive lib${name}.a")
      else()
        set(FORMPURSUIT_STATIC_${upper} "FORMPURSUIT_STATIC_${upper}-NOTFOUND" CACHE FILEPATH "Static archive lib${name}.a")
      endif()
    endif()
  endfunction()

  # Appends the archives of a group (in link order) to `out` when all are found, and otherwise
  # the group's shared libraries, with a message naming the missing archives. A static group
  # appends `sonames` (the name prefixes of the shared libraries it replaces) to
  # FORMPURSUIT_STATIC_REPLACED, which the test static_deps checks against the executable.
  function(formpursuit_static_group out group shared sonames)
    set(archives)
    set(missing)
    foreach(name IN LISTS ARGN)
      string(TOUPPER ${name} upper)
      if(FORMPURSUIT_STATIC_${upper} AND EXISTS "${FORMPURSUIT_STATIC_${upper}}")
        list(APPEND archives ${FORMPURSUIT_STATIC_${upper}})
      else()
        list(APPEND missing lib${name}.a)
      endif()
    endforeach()
    if(missing)
      string(REPLACE ";" " " missing "${missing}")
      message(STATUS "FORMPURSUIT_STATIC_DEPS: ${group}: shared (not found: ${missing})")
      set(${out} ${${out}} ${shared} PARENT_SCOPE)
    else()
      set(names)
      foreach(archive IN LISTS archives)
        get_filename_component(name ${archive} NAME)
        list(APPEND names ${name})
      endforeach()
      string(REPLACE ";" " " names "${names}")
      message(STATUS "FORMPURSUIT_STATIC_DEPS: ${group}: static (${names})")
      set(${out} ${${out}} ${archives} PARENT_SCOPE)
      set(FORMPURSUIT_STATIC_REPLACED ${FORMPURSUIT_STATIC_REPLACED} ${sonames} PARENT_SCOPE)
    endif()
  endfunction()

  # SUNDIALS: libsundials_cvode.a holds CVODE with the serial N_Vector, the sparse matrix, SPGMR
  # and the generic objects; the KLU linear solver is the only module of its own.
  formpursuit_find_archive(sundials_sunlinsolklu "")
  formpursuit_find_archive(sundials_cvode "")
  # KLU with its orderings (what libklu.so links).
  foreach(name klu amd colamd btf suitesparseconfig)
    formpursuit_find_archive(${name} "")
  endforeach()
  # LAPACKE over the reference LAPACK and BLAS, compiled Fortran: libgfortran and libquadmath.
  formpursuit_find_archive(lapacke "")
  formpursuit_find_archive(lapack ${formpursuit_arch_lib}/lapack)
  formpursuit_find_archive(blas ${formpursuit_arch_lib}/blas)
  formpursuit_find_runtime_archive(gfortran)
  formpursuit_find_runtime_archive(quadmath)

  set(formpursuit_static_libs)
  # The C++ runtime and libgcc: always static with the option (the flags below).
  set(FORMPURSUIT_STATIC_REPLACED "libstdc++" "libgcc_s")
  formpursuit_static_group(formpursuit_static_libs "SUNDIALS"
    "SUNDIALS::cvode_shared;SUNDIALS::sunmatrixsparse_shared;SUNDIALS::sunlinsolklu_shared" "libsundials_"
    sundials_sunlinsolklu sundials_cvode)
  formpursuit_static_group(formpursuit_static_libs "KLU" "${FORMPURSUIT_KLU_LIBRARY}"
    "libklu;libamd;libcolamd;libbtf;libsuitesparseconfig"
    klu amd colamd btf suitesparseconfig)
  formpursuit_static_group(formpursuit_static_libs "LAPACK and BLAS" "${LAPACKE_LIBRARY};${LAPACK_LIBRARY}"
    "liblapacke;liblapack;libblas;libtmglib;libgfortran;libquadmath"
    lapacke lapack blas gfortran quadmath)
  target_link_libraries(formpursuit_deps_static INTERFACE ${formpursuit_static_libs} m)

  set_target_properties(formpursuit PROPERTIES FORMPURSUIT_STATIC_DEPS ON)
  # The C++ runtime and libgcc too (GCC and Clang both take these flags). The MPI module that a
  # launcher's run dlopens (src/mpi/) keeps the shared libstdc++: nothing of the C++ runtime's
  # state crosses between the two (docs/performance.md, section 12).
  target_link_options(formpursuit PRIVATE -static-libstdc++ -static-libgcc)
endif()
# ---- end of start-up ------------------------------------------------------------------------
