# Toplevel of the RATS catkin workspace. The repository root is the source space; the packages
# live in src/<package>. Build with `make build`, which runs
#   catkin_make --source . -DPYTHON_EXECUTABLE=.venv/bin/python
# (build/ and devel/ are ignored by catkin's package crawl: they hold a CATKIN_IGNORE marker).
#
# Shared CMake helpers for the packages (cmake/*.cmake, e.g. rats_pybind11.cmake) are put on
# CMAKE_MODULE_PATH here, written once for every package.
cmake_minimum_required(VERSION 3.10)
project(Project)  # catkin's toplevel name; a literal project() call belongs in the top file
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_LIST_DIR}/cmake")
include(/usr/share/catkin/cmake/toplevel.cmake)

# The workspace-level suites (tests/unit: installer, runner, manifests; tests/system: the install
# space, RViz; tests/robustness: the thesis' robustness protocol) join catkin's run_tests too,
# under the toplevel project.
if(CATKIN_ENABLE_TESTING)
  include(rats_testing)
  rats_add_pytest(workspace_unit ${CMAKE_CURRENT_LIST_DIR}/tests/unit)
  rats_add_pytest(workspace_system ${CMAKE_CURRENT_LIST_DIR}/tests/system)
  rats_add_pytest(workspace_robustness ${CMAKE_CURRENT_LIST_DIR}/tests/robustness)
endif()
