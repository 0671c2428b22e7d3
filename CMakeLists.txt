# nrmf: Neural Riemannian Motion Fields in C++ (DESIGN §5 architecture).
cmake_minimum_required(VERSION 3.25)
project(nrmf VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(NRMF_NATIVE "Build for the build machine's CPU only (-march=native); default: portable, the field kernel chosen at run time" OFF)
option(NRMF_BUILD_TESTS "Build the GoogleTest suites" ON)
option(NRMF_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(NRMF_BUILD_EXPERIMENTS "Build the experiment programs" ON)
option(NRMF_BUILD_PYTHON "Build the Python module nrmf (pybind11; build/python/nrmf)" ON)
option(NRMF_WITH_MPI "MPI batch runs and training under mpirun, when MPI is found" ON)
option(NRMF_SANITIZE "AddressSanitizer + UndefinedBehaviorSanitizer build (scripts/sanitize.sh)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(faiss REQUIRED)
find_package(ZLIB REQUIRED)
# libzip through pkg-config: Debian 12's libzip-config.cmake names /usr/bin/zipcmp, which
# libzip-dev does not install, so find_package(libzip) fails on a machine without the zip tools.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(Vulkan REQUIRED COMPONENTS glslangValidator)
if(NRMF_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
  if(NOT MPI_CXX_FOUND)
    if(DEFINED ENV{CI})
      message(FATAL_ERROR "MPI (Debian libopenmpi-dev) not found; scripts/setup.sh installs it")
    endif()
    message(STATUS "MPI not found: nrmf runs as one process (mpirun batch runs and training need libopenmpi-dev)")
  endif()
endif()

# The Python module links the static libraries into a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Every program lands in build/ (build/nrmf, build/test_*, build/bench_*, build/<experiment>).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

add_compile_options(-Wall -Wextra -Wpedantic)
# Parallelism is explicit (OpenMP over samples and frames); Eigen's own OpenMP GEMM would split
# the small per-frame products of IK and slowed the denoise initialisation twofold.
add_compile_definitions(EIGEN_DONT_PARALLELIZE)
if(NRMF_NATIVE)
  add_compile_options(-march=native)
  # GCC 12 flags the deliberately undefined lanes of _mm512_undefined_* in Eigen's AVX-512 packet
  # code, inlined into our files (GCC bug 105593); only the native build reaches that code.
  add_compile_options(-Wno-maybe-uninitialized)
endif()
option(NRMF_WERROR "Treat warnings as errors (CI)" OFF)
if(NRMF_WERROR)
  add_compile_options(-Werror)
endif()
if(NRMF_SANITIZE)
  # UBSan's null and alignment checks on every Eigen access took 40 % of the build (commands_tasks.cpp:
  # 27 -> 17 s): ASan reports a null dereference itself, and the fuzzers keep the full set on the readers,
  # where unaligned loads from file bytes would come from (docs/robustness.md).
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=null,alignment -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Tests that cap the address space with ulimit cannot run under ASan's shadow memory.
  add_compile_definitions(NRMF_SANITIZED)
endif()

# The data directory tests and experiments read (DESIGN §3); NRMF_DATA overrides it at run time.
set(NRMF_DEFAULT_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Default training data directory")

add_subdirectory(kernels)
add_subdirectory(host)
if(NRMF_BUILD_EXPERIMENTS)
  add_subdirectory(experiments)
endif()
if(NRMF_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
# After enable_testing: the module's pytest suites are ctest entries.
if(NRMF_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(NRMF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
