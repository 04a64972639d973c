# Blender test suites: headless Blender (label "blender") and real-window tests under Xvfb with
# simulated input (label "gui"). Both load the libmien built here through MIEN_LIBRARY and keep
# TMPDIR and Blender's user config in scratch folders of the build tree. The headless suite
# also runs the mien-check built here ($MIEN_CHECK, with the same Blender).
find_program(MIEN_BLENDER blender)
find_program(MIEN_XVFB_RUN xvfb-run)
find_program(MIEN_TIMEOUT timeout)

if(NOT MIEN_BLENDER)
  message(STATUS "Blender not found: the Blender test suites are not registered")
else()
  set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/scratch)
  foreach(d headless/tmp headless/config gui/tmp gui/config screenshots bench/tmp bench/config)
    file(MAKE_DIRECTORY ${_scratch}/${d})
  endforeach()

  add_test(NAME blender.headless
    COMMAND ${MIEN_BLENDER} -b --factory-startup --python-exit-code 1
            --python ${CMAKE_CURRENT_SOURCE_DIR}/blender/run.py)
  set_tests_properties(blender.headless PROPERTIES
    LABELS blender TIMEOUT 900
    ENVIRONMENT "MIEN_LIBRARY=$<TARGET_FILE:mien>;TMPDIR=${_scratch}/headless/tmp;BLENDER_USER_CONFIG=${_scratch}/headless/config;MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR};MIEN_HEADLESS_SUMMARY=${_scratch}/headless/summary.txt;MIEN_CHECK=$<TARGET_FILE:mien-check>")

  if(MIEN_XVFB_RUN)
    file(GLOB _gui_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gui/test_*.py)
    foreach(t ${_gui_tests})
      get_filename_component(name ${t} NAME_WE)
      string(REPLACE "test_" "" name ${name})
      add_test(NAME gui.${name}
        COMMAND ${MIEN_TIMEOUT} 600 ${MIEN_XVFB_RUN} -a -s "-screen 0 1920x1080x24"
                ${MIEN_BLENDER} --factory-startup --enable-event-simulate --python-exit-code 1
                --python ${t})
      set_tests_properties(gui.${name} PROPERTIES
        LABELS gui TIMEOUT 900 RUN_SERIAL TRUE
        ENVIRONMENT "MIEN_LIBRARY=$<TARGET_FILE:mien>;TMPDIR=${_scratch}/gui/tmp;BLENDER_USER_CONFIG=${_scratch}/gui/config;MIEN_SCREENSHOTS=${_scratch}/screenshots;MIEN_GUI_TIMEOUT=500")
    endforeach()
  else()
    message(STATUS "xvfb-run not found: the real-window (gui) tests are not registered")
  endif()
endif()

# The headless suite on each bpy build of bpy/versions.txt (Blender as a Python module, run by
# its own venv's Python: run.py imports bpy, then pytest in-process). Label: the bpy label.
include(${CMAKE_CURRENT_SOURCE_DIR}/bpy/bpy.cmake)
foreach(label ${MIEN_BPY_LABELS})
  if(NOT MIEN_BPY_${label}_FOUND)
    mien_bpy_missing_test(blender.headless.${label} ${label})
    continue()
  endif()
  set(_s ${CMAKE_CURRENT_BINARY_DIR}/scratch/headless-${label})
  foreach(d tmp config)
    file(MAKE_DIRECTORY ${_s}/${d})
  endforeach()
  add_test(NAME blender.headless.${label}
    COMMAND ${MIEN_BPY_${label}_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/blender/run.py)
  set_tests_properties(blender.headless.${label} PROPERTIES
    LABELS "blender;bpy;${label}" TIMEOUT 900
    ENVIRONMENT "MIEN_LIBRARY=$<TARGET_FILE:mien>;TMPDIR=${_s}/tmp;BLENDER_USER_CONFIG=${_s}/config;MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR};MIEN_HEADLESS_SUMMARY=${_s}/summary.txt;MIEN_CHECK=$<TARGET_FILE:mien-check>;MIEN_CHECK_BLENDER=${MIEN_BPY_${label}_BLENDER}")
endforeach()

# the tests of the native checker live in tests/check/
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/check/CMakeLists.txt)
  add_subdirectory(check)
endif()

# mien_install_test(NAME BLENDER SCRIPT ZIP LABELS FOLDERS...): SCRIPT (tests/extension/) run by
# BLENDER on ZIP, with each of FOLDERS (config, scripts, extensions) a scratch user folder. The
# zips come from the release builds (the fixture mien_release, tests/packaging/).
function(mien_install_test name blender script zip labels)
  set(_s ${CMAKE_CURRENT_BINARY_DIR}/scratch/${name})
  set(_env "TMPDIR=${_s}/tmp")
  file(MAKE_DIRECTORY ${_s}/tmp)
  foreach(d ${ARGN})
    file(MAKE_DIRECTORY ${_s}/${d})
    string(TOUPPER ${d} _var)
    list(APPEND _env "BLENDER_USER_${_var}=${_s}/${d}")
  endforeach()
  add_test(NAME ${name}
    COMMAND ${blender} -b --python-exit-code 1 --python ${CMAKE_CURRENT_SOURCE_DIR}/extension/${script} -- ${zip})
  set_tests_properties(${name} PROPERTIES LABELS "${labels}" TIMEOUT 300
    FIXTURES_REQUIRED mien_release ENVIRONMENT "${_env}")
endfunction()

# The linux-x64 extension zip, and the all-platforms zip (its files in one folder mien/),
# installed through Blender's own extension operator into each bpy build (4.2+), enabled, its
# library loaded, one enforced edit; then the library found in the extension's user folder.
set(_zip_prefix ${CMAKE_BINARY_DIR}/mien-${PROJECT_VERSION})
foreach(label ${MIEN_BPY_LABELS})
  if(NOT MIEN_BPY_${label}_FOUND)
    mien_bpy_missing_test(extension.install.${label} ${label})
    continue()
  endif()
  foreach(kind install install_all_platforms)
    set(_zip ${_zip_prefix}-linux-x64.zip)
    if(kind STREQUAL "install_all_platforms")
      set(_zip ${_zip_prefix}-all-platforms.zip)
    endif()
    mien_install_test(extension.${kind}.${label} ${MIEN_BPY_${label}_BLENDER} test_install.py ${_zip}
                      "extension;blender;bpy;${label}" config scripts extensions)
  endforeach()
endforeach()

# The all-platforms zip installed as a legacy add-on into Debian's Blender 3.4.
if(MIEN_BLENDER)
  mien_install_test(extension.legacy_install "${MIEN_BLENDER};--factory-startup" test_install_legacy.py
                    ${_zip_prefix}-all-platforms.zip "extension;blender" config scripts)
endif()

# The engine's drags against an outside oracle: linear programming (SciPy's HiGHS, Debian's
# python3-scipy, so Debian's own Python) on random models, fixed seeds (tests/oracle/).
find_program(MIEN_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(MIEN_SYSTEM_PYTHON)
  add_test(NAME oracle.drags
    COMMAND ${MIEN_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/oracle/test_oracle.py
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/oracle)
  set_tests_properties(oracle.drags PROPERTIES LABELS "oracle" TIMEOUT 600
    ENVIRONMENT "MIEN_LIBRARY=$<TARGET_FILE:mien>")
  # Every requirement kind, time and value drags, every blocking policy, against an
  # enumeration of small models' grids (tests/oracle/brute.py).
  add_test(NAME oracle.brute_force
    COMMAND ${MIEN_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/oracle/test_brute.py
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/oracle)
  set_tests_properties(oracle.brute_force PROPERTIES LABELS "oracle" TIMEOUT 300
    ENVIRONMENT "MIEN_LIBRARY=$<TARGET_FILE:mien>")
  add_test(NAME oracle.dead_end_duration_ratio
    COMMAND ${MIEN_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/oracle/test_dead_end.py
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/oracle)
  set_tests_properties(oracle.dead_end_duration_ratio PROPERTIES LABELS "oracle" TIMEOUT 300
    ENVIRONMENT "MIEN_LIBRARY=$<TARGET_FILE:mien>")
endif()
