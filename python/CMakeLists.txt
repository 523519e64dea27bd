# The Python module softmanip (docs/python.md): the extension softmanip._core (pybind11) and the
# pure-Python package around it, assembled in ${PROJECT_BINARY_DIR}/python/softmanip so that
# PYTHONPATH=build/python python3 -c "import softmanip" works after scripts/build.sh.
#
# The extension links the library softmanip only. It does not link softmanip::app_solver: that
# target's OpenMP symbols only take effect when defined in the executable ahead of libgomp, which a
# module loaded into a Python process cannot be (docs/python.md, "Threads").

# The static library goes into a shared object.
set_target_properties(softmanip PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(SOFTMANIP_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/softmanip)
pybind11_add_module(softmanip_python MODULE src/module.cpp)
target_link_libraries(softmanip_python PRIVATE softmanip::softmanip)
softmanip_warnings(softmanip_python)
softmanip_third_party_maybe_uninitialized(softmanip_python) # pybind11's Eigen caster
set_target_properties(softmanip_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${SOFTMANIP_PYTHON_DIR})

# The pure-Python files, copied next to the extension (configure_file re-runs when they change).
set(SOFTMANIP_PYTHON_FILES __init__.py _errors.py _results.py plotting.py sweep.py)
foreach(f ${SOFTMANIP_PYTHON_FILES})
  configure_file(softmanip/${f} ${SOFTMANIP_PYTHON_DIR}/${f} COPYONLY)
endforeach()
