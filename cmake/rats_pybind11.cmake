# rats_add_pybind11_module(<target> <sources...> [LINK_LIBRARIES <libs...>] [MODULE_NAME <name>])
#
# Builds a pybind11 extension module into the package's devel Python directory so that it
# merges with the package's pure-Python sources: after `source devel/setup.bash`,
# `import <package>` finds src/<package>/src/<package>/*.py *and* <package>/<name>.so.
# (catkin's generated devel __init__.py extends the package path to the source directory,
# the way the Orocos KDL and TRAC-IK bindings do it.) The module is installed next to the
# Python package too.
#
# <target> must be unique across the workspace (catkin_make builds one CMake project), so name
# it after the package (e.g. rats_ik_core); MODULE_NAME (default `_core`) is the file name Python
# imports: `from rats_ik import _core`. Call it after catkin_package() and catkin_python_setup().
# catkin defines PYTHON_VERSION; pybind11 reads PYBIND11_PYTHON_VERSION (and PYTHON_EXECUTABLE,
# which `make build` sets to the venv interpreter).
if(DEFINED PYTHON_VERSION AND NOT DEFINED PYBIND11_PYTHON_VERSION)
  set(PYBIND11_PYTHON_VERSION ${PYTHON_VERSION})
endif()
find_package(pybind11 CONFIG REQUIRED)

function(rats_add_pybind11_module target)
  cmake_parse_arguments(ARG "" "MODULE_NAME" "LINK_LIBRARIES" ${ARGN})
  if(NOT ARG_MODULE_NAME)
    set(ARG_MODULE_NAME _core)
  endif()
  if(NOT ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "rats_add_pybind11_module(${target}): no sources given")
  endif()
  pybind11_add_module(${target} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${target} PRIVATE ${ARG_LINK_LIBRARIES})
  set_target_properties(${target} PROPERTIES
    OUTPUT_NAME ${ARG_MODULE_NAME}
    LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION})
  install(TARGETS ${target}
    LIBRARY DESTINATION ${CATKIN_GLOBAL_PYTHON_DESTINATION}/${PROJECT_NAME})
endfunction()

# rats_add_gtest() lives in rats_testing.cmake (with the catkin run_tests registration).
include(rats_testing)
