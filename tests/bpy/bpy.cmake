# The bpy builds of tests/bpy/versions.txt, as tools/install-bpy.sh lays them out in the build
# folder. Sets MIEN_BPY_LABELS and, per LABEL, MIEN_BPY_<LABEL>_VERSION, _PYTHON (the venv's
# interpreter), _BLENDER (the launcher standing in for Blender's executable) and _FOUND.
# mien_bpy_missing_test(NAME LABEL) registers a test that fails, saying how to install it: a
# bpy that is not there fails the run instead of passing by absence.
include_guard(DIRECTORY)
get_property(_bpy_reported GLOBAL PROPERTY MIEN_BPY_REPORTED)
set_property(GLOBAL PROPERTY MIEN_BPY_REPORTED TRUE)
file(STRINGS ${PROJECT_SOURCE_DIR}/tests/bpy/versions.txt _bpy_lines REGEX "^bpy")
set(MIEN_BPY_LABELS "")
foreach(line ${_bpy_lines})
  string(REGEX REPLACE "[ \t]+" ";" f "${line}")
  list(GET f 0 label)
  list(GET f 1 version)
  list(APPEND MIEN_BPY_LABELS ${label})
  set(dir ${CMAKE_BINARY_DIR}/bpy/${label})
  set(MIEN_BPY_${label}_VERSION ${version})
  set(MIEN_BPY_${label}_PYTHON ${dir}/venv/bin/python)
  set(MIEN_BPY_${label}_BLENDER ${dir}/blender)
  if(EXISTS ${dir}/installed AND EXISTS ${dir}/blender)
    set(MIEN_BPY_${label}_FOUND TRUE)
  else()
    set(MIEN_BPY_${label}_FOUND FALSE)
    if(NOT _bpy_reported)
      message(STATUS "bpy ${version} (${label}) is not installed in ${dir}: its tests are registered "
                     "to fail; install it with tools/install-bpy.sh (tools/install-deps.sh runs it)")
    endif()
  endif()
endforeach()

function(mien_bpy_missing_test name label)
  add_test(NAME ${name}
    COMMAND sh -c "echo 'bpy ${MIEN_BPY_${label}_VERSION} (${label}) is not installed in ${CMAKE_BINARY_DIR}/bpy/${label}: run tools/install-bpy.sh, then configure again' >&2; exit 1")
  set_tests_properties(${name} PROPERTIES LABELS "blender;bpy;${label}")
endfunction()
