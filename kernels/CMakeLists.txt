# Computing code: SO(3), skeleton and forward kinematics (DESIGN §5).
add_library(nrmf_kernels STATIC
  skeleton/skeleton.cpp
  skeleton/forward_kinematics.cpp
  mlp/field_net.cpp
  mlp/reference.cpp
  mlp/fast.cpp
)
target_include_directories(nrmf_kernels PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(nrmf_kernels PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
