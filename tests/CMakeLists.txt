# One GoogleTest executable per module folder (DESIGN §5), labelled by backend.
include(GoogleTest)

add_executable(test_kernels
  kernels/test_so3.cpp
  kernels/test_skeleton.cpp
  kernels/test_mlp.cpp
  kernels/test_projection.cpp
)
target_link_libraries(test_kernels PRIVATE nrmf_kernels GTest::gtest_main)
gtest_discover_tests(test_kernels PROPERTIES LABELS cpu DISCOVERY_TIMEOUT 60)

add_executable(test_host
  host/test_bvh.cpp
  host/test_npy.cpp
  host/test_import.cpp
  host/test_states.cpp
  host/test_dataset.cpp
  host/test_fields.cpp
  host/test_projection.cpp
  host/test_tto.cpp
  host/test_cli.cpp
  host/test_robustness.cpp
  host/test_amass.cpp
  host/test_report.cpp
)
target_link_libraries(test_host PRIVATE nrmf_host GTest::gtest_main ZLIB::ZLIB)
target_compile_definitions(test_host PRIVATE
  NRMF_TEST_DATA="${NRMF_DEFAULT_DATA}"
  NRMF_BINARY="$<TARGET_FILE:nrmf>"
  NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_host nrmf)
gtest_discover_tests(test_host PROPERTIES LABELS cpu DISCOVERY_TIMEOUT 60)

add_executable(test_vulkan vulkan/test_vulkan.cpp)
target_link_libraries(test_vulkan PRIVATE nrmf_host GTest::gtest_main)
target_compile_definitions(test_vulkan PRIVATE NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}" NRMF_BINARY="$<TARGET_FILE:nrmf>")
add_dependencies(test_vulkan nrmf)
gtest_discover_tests(test_vulkan PROPERTIES LABELS vulkan DISCOVERY_TIMEOUT 60)
