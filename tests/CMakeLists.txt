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

# The linux-x64 extension zip installed through Blender's own operator into each bpy build
# (4.2+, fresh scratch user folders), enabled, its library loaded, one enforced edit. The zip
# comes from the release builds (the fixture mien_release, tests/packaging/).
set(MIEN_EXTENSION_TEST_ZIP ${CMAKE_BINARY_DIR}/mien-${PROJECT_VERSION}-linux-x64.zip)
foreach(label ${MIEN_BPY_LABELS})
  if(NOT MIEN_BPY_${label}_FOUND)
    mien_bpy_missing_test(extension.install.${label} ${label})
    continue()
  endif()
  set(_s ${CMAKE_CURRENT_BINARY_DIR}/scratch/extension-${label})
  foreach(d config scripts extensions tmp)
    file(MAKE_DIRECTORY ${_s}/${d})
  endforeach()
  add_test(NAME extension.install.${label}
    COMMAND ${MIEN_BPY_${label}_BLENDER} -b --python-exit-code 1
            --python ${CMAKE_CURRENT_SOURCE_DIR}/extension/test_install.py -- ${MIEN_EXTENSION_TEST_ZIP})
  set_tests_properties(extension.install.${label} PROPERTIES
    LABELS "extension;blender;bpy;${label}" TIMEOUT 300
    FIXTURES_REQUIRED mien_release
    ENVIRONMENT "BLENDER_USER_CONFIG=${_s}/config;BLENDER_USER_SCRIPTS=${_s}/scripts;BLENDER_USER_EXTENSIONS=${_s}/extensions;TMPDIR=${_s}/tmp")
endforeach()
