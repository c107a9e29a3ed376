# core/'s layers are enforced by the build (core/CMakeLists.txt): a layer sees only its own and
# its dependencies' headers. This test compiles an include of a layer above from inside one below
# and passes only when the compiler refuses it for exactly that reason: the header is not there.
add_test(NAME core_layers_refuse_an_upward_include
  COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only
          -I${PROJECT_BINARY_DIR}/core/layers/linalg
          ${CMAKE_CURRENT_SOURCE_DIR}/upward_include.cc)
set_tests_properties(core_layers_refuse_an_upward_include PROPERTIES
  PASS_REGULAR_EXPRESSION "core/spline/bspline_basis.h: No such file or directory")
