# The Python module: the package keypose/ (pure-Python __init__.py, type stubs, py.typed) and its
# compiled extension keypose/_keypose*.so, laid out in the build folder as they are installed, so
# that PYTHONPATH=<build>/python imports the fresh build (tests/python, scripts/install-python).
set(KEYPOSE_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/keypose)

pybind11_add_module(keypose_python MODULE
  src/module.cpp src/options.cpp src/motion.cpp src/stages.cpp src/analysis.cpp src/retime.cpp
  src/vocabulary.cpp src/compare.cpp)
target_link_libraries(keypose_python PRIVATE keypose keypose_warnings)
target_compile_definitions(keypose_python PRIVATE KEYPOSE_VERSION="${PROJECT_VERSION}")
set_target_properties(keypose_python PROPERTIES
  OUTPUT_NAME _keypose
  LIBRARY_OUTPUT_DIRECTORY ${KEYPOSE_PYTHON_PACKAGE_DIR})

# The pure-Python files, copied beside the extension (again whenever one changes).
set(KEYPOSE_PYTHON_FILES __init__.py __init__.pyi py.typed)
set(copied)
foreach(f ${KEYPOSE_PYTHON_FILES})
  add_custom_command(OUTPUT ${KEYPOSE_PYTHON_PACKAGE_DIR}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/keypose/${f}
                             ${KEYPOSE_PYTHON_PACKAGE_DIR}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/keypose/${f}
                     VERBATIM)
  list(APPEND copied ${KEYPOSE_PYTHON_PACKAGE_DIR}/${f})
endforeach()
add_custom_target(keypose_python_files ALL DEPENDS ${copied})
add_dependencies(keypose_python keypose_python_files)

# Where the package is, for tests/CMakeLists.txt (PYTHONPATH of the Python tests).
set(KEYPOSE_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)
