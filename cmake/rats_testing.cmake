# Test registration shared by the packages: every suite `make test` (tools/run_tests.py) runs is
# also a catkin run_tests target, so `catkin_make run_tests && catkin_test_results` runs the same
# suites (results in build/test_results/<package>/).
#
# rats_add_package_tests()
#   test/unit/       -> run_tests_<pkg>_pytest_unit (pytest, no master, as tools/run_tests.py)
#   test/rostest/*.test -> add_rostest() each (run_tests_<pkg>_rostest_test_rostest_<file>)
#   Call it once per package, after catkin_package(); a no-op without CATKIN_ENABLE_TESTING.
#
# rats_add_gtest(<target> <sources...> [LINK_LIBRARIES <libs...>])
#   A GoogleTest executable registered with CTest (label gtest: `ctest --test-dir build -L gtest`,
#   what tools/run_tests.py runs, no master needed) and as run_tests_<pkg>_gtest_<target>.

set(RATS_PYTEST_ARGS -q -p no:cacheprovider -p no:dash --timeout=300 -o junit_family=xunit2)

function(rats_add_pytest name dir)
  if(NOT CATKIN_ENABLE_TESTING)
    return()
  endif()
  set(results "${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/pytest-${name}.xml")
  # catkin's run_tests.py takes the command as one string (as catkin_add_nosetests passes it)
  string(REPLACE ";" " " cmd "${PYTHON_EXECUTABLE};-m;pytest;${RATS_PYTEST_ARGS};--junitxml=${results};${dir}")
  catkin_run_tests_target("pytest" ${name} "pytest-${name}.xml" COMMAND "${cmd}"
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
endfunction()

function(rats_add_package_tests)
  if(NOT CATKIN_ENABLE_TESTING)
    return()
  endif()
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/test/unit)
    rats_add_pytest(unit ${CMAKE_CURRENT_SOURCE_DIR}/test/unit)
  endif()
  # CONFIGURE_DEPENDS: a new .test file re-runs CMake at the next build, so it is registered at once
  file(GLOB rostests CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/test/rostest/*.test)
  if(rostests)
    find_package(rostest REQUIRED)
    foreach(t ${rostests})
      add_rostest(${t})
    endforeach()
  endif()
endfunction()

function(rats_add_gtest target)
  if(NOT CATKIN_ENABLE_TESTING)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "LINK_LIBRARIES" ${ARGN})
  find_package(GTest REQUIRED)
  add_executable(${target} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${target} PRIVATE GTest::gtest GTest::gtest_main ${ARG_LINK_LIBRARIES})
  add_test(NAME ${target} COMMAND ${target} --gtest_output=xml:${CMAKE_BINARY_DIR}/gtest_results/${target}.xml)
  set_tests_properties(${target} PROPERTIES LABELS gtest)
  catkin_run_tests_target("gtest" ${target} "gtest-${target}.xml"
    COMMAND "$<TARGET_FILE:${target}> --gtest_output=xml:${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/gtest-${target}.xml"
    DEPENDENCIES ${target})
endfunction()
