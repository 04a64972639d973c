# Tests that run outside Blender with Debian's python3 and pytest (python3-pytest), whatever
# python3 comes first on the PATH.
find_program(MIEN_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT MIEN_SYSTEM_PYTHON)
  find_program(MIEN_SYSTEM_PYTHON python3 REQUIRED)
endif()

# mien_system_pytest(NAME FILE LABEL label [FIXTURES fixture...] [ENVIRONMENT VAR=value...])
function(mien_system_pytest name file)
  cmake_parse_arguments(arg "" "LABEL" "FIXTURES;ENVIRONMENT" ${ARGN})
  add_test(NAME ${name}
    COMMAND ${MIEN_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider ${file})
  set_tests_properties(${name} PROPERTIES LABELS ${arg_LABEL} TIMEOUT 120
                       ENVIRONMENT "${arg_ENVIRONMENT}")
  if(arg_FIXTURES)
    set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED "${arg_FIXTURES}")
  endif()
endfunction()
