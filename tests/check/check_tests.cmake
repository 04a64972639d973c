# Command tests of mien-check, included from native/tools/CMakeLists.txt so that they
# exist wherever the command is built. Python standard library only (no pytest on Debian's CI).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
set(MIEN_CHECK_TEST_SCRIPT ${PROJECT_SOURCE_DIR}/tests/check/test_mien_check.py)
foreach(group CsvTests RobustTests BadInputTests BlendTests)
  add_test(NAME check.mien_check.${group}
           COMMAND Python3::Interpreter ${MIEN_CHECK_TEST_SCRIPT} ${group})
  set_tests_properties(check.mien_check.${group} PROPERTIES
    ENVIRONMENT "MIEN_CHECK=$<TARGET_FILE:mien-check>;MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR};MIEN_SHARED_DIR=${PROJECT_SOURCE_DIR}/../shared;MIEN_BUILD_DIR=${CMAKE_BINARY_DIR};MIEN_CMAKE=${CMAKE_COMMAND}"
    LABELS "check"
    TIMEOUT 600)
endforeach()
set_tests_properties(check.mien_check.BlendTests check.mien_check.BadInputTests PROPERTIES LABELS "check;blender")
add_test(NAME check.mien_check.LipsyncTests
         COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/tests/check/test_lipsync_check.py)
set_tests_properties(check.mien_check.LipsyncTests PROPERTIES
  ENVIRONMENT "MIEN_CHECK=$<TARGET_FILE:mien-check>;MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  LABELS "check" TIMEOUT 300)

# mien-check on .blend files read by each bpy build (tests/bpy/versions.txt) through its
# launcher, and the Check tests' scenes made there too.
include(${PROJECT_SOURCE_DIR}/tests/bpy/bpy.cmake)
foreach(label ${MIEN_BPY_LABELS})
  if(NOT MIEN_BPY_${label}_FOUND)
    mien_bpy_missing_test(check.mien_check.BlendTests.${label} ${label})
    continue()
  endif()
  add_test(NAME check.mien_check.BlendTests.${label}
           COMMAND Python3::Interpreter ${MIEN_CHECK_TEST_SCRIPT} BpyBlendTests)
  set_tests_properties(check.mien_check.BlendTests.${label} PROPERTIES
    ENVIRONMENT "MIEN_CHECK=$<TARGET_FILE:mien-check>;MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR};MIEN_SHARED_DIR=${PROJECT_SOURCE_DIR}/../shared;MIEN_BUILD_DIR=${CMAKE_BINARY_DIR};MIEN_CMAKE=${CMAKE_COMMAND};MIEN_BLENDER=${MIEN_BPY_${label}_BLENDER}"
    LABELS "check;blender;bpy;${label}"
    TIMEOUT 600)
endforeach()

# The two checkers of .csv takes (on columns, the default, and --checker engine) compared run by
# run on every .csv command test and every example requirement file.
add_test(NAME check.mien_check.ColumnCheckerTests
         COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/tests/check/test_column_check.py)
set_tests_properties(check.mien_check.ColumnCheckerTests PROPERTIES
  ENVIRONMENT "MIEN_CHECK=$<TARGET_FILE:mien-check>;MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR};MIEN_SHARED_DIR=${PROJECT_SOURCE_DIR}/../shared;MIEN_BUILD_DIR=${CMAKE_BINARY_DIR};MIEN_CMAKE=${CMAKE_COMMAND}"
  LABELS "check;blender" TIMEOUT 900)
