# libFuzzer harnesses for the readers (docs/robustness.md): a separate clang project so that only the
# code under test carries coverage instrumentation. Built and run by scripts/fuzz.sh.
cmake_minimum_required(VERSION 3.25)
project(nrmf_fuzz C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzzers need clang (CXX=clang++)")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(ZLIB REQUIRED)
# libzip through pkg-config: Debian 12's libzip-config.cmake names /usr/bin/zipcmp, which
# libzip-dev does not install, so find_package(libzip) fails on a machine without the zip tools.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)

set(src ${CMAKE_SOURCE_DIR}/..)
set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_library(nrmf_readers STATIC
  ${src}/host/io/text_file.cpp ${src}/host/io/bvh.cpp ${src}/host/io/npy.cpp ${src}/host/io/json_text.cpp ${src}/host/io/camera.cpp
  ${src}/host/io/hdf5_file.cpp ${src}/host/io/npz.cpp ${src}/host/model/model.cpp ${src}/host/priors/rotation_prior.cpp ${src}/host/priors/window_prior.cpp ${src}/host/priors/motion_library.cpp ${src}/host/import/amass.cpp
  ${src}/host/import/source_profile.cpp ${src}/host/import/retarget.cpp ${src}/host/import/clean.cpp
  ${src}/host/import/resample.cpp ${src}/host/import/import.cpp
  ${src}/host/motion/motion.cpp ${src}/host/motion/states.cpp
  ${src}/kernels/skeleton/skeleton.cpp ${src}/kernels/skeleton/forward_kinematics.cpp ${src}/kernels/mlp/field_net.cpp
  ${src}/kernels/priors/rotation_prior.cpp ${src}/kernels/priors/window_prior.cpp)
target_include_directories(nrmf_readers PUBLIC ${src})
# The readers name the shipped joint maps (maps/*.json) in an unknown skeleton's error.
target_compile_definitions(nrmf_readers PRIVATE NRMF_SOURCE_DIR="${src}")
target_compile_options(nrmf_readers PUBLIC ${sanitizers} -fsanitize=fuzzer-no-link -g -O1)
target_link_libraries(nrmf_readers PUBLIC Eigen3::Eigen HDF5::HDF5 nlohmann_json::nlohmann_json ZLIB::ZLIB PkgConfig::LIBZIP)
target_link_options(nrmf_readers PUBLIC ${sanitizers})

foreach(t bvh npy camera model amass)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE nrmf_readers)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endforeach()
