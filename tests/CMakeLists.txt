# Catch2 v2 (Debian's catch2 package); each TEST_CASE becomes one ctest test.
find_package(Catch2 2 REQUIRED CONFIG)
include(Catch)

add_executable(shearcell_tests
  support/main.cpp
  support/tolerance.cpp
  support/test_tolerance.cpp
  core/test_contact.cpp
  core/test_single_grain.cpp
  core/test_reversibility.cpp
  core/test_fixed_grains.cpp
  core/test_guards.cpp
  neighbor/test_neighbor_list.cpp
  io/test_config.cpp
  io/test_import_export.cpp
  io/test_hdf5.cpp
  io/test_run_command.cpp
)
target_include_directories(shearcell_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(shearcell_tests PRIVATE shearcell_lib shearcell_options Catch2::Catch2)
target_compile_definitions(shearcell_tests PRIVATE
  SHEARCELL_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
catch_discover_tests(shearcell_tests)
