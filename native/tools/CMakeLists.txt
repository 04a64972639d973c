# mien-check: the command-line checker. Added by native/CMakeLists.txt.
if(NOT MIEN_PORTABLE_BUILD)
  find_package(CLI11 REQUIRED)
endif()

add_executable(mien-check mien_check.cpp batch.cpp junit.cpp)
target_link_libraries(mien-check PRIVATE mien_engine CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
target_compile_options(mien-check PRIVATE ${MIEN_WARNINGS})
# Run from its build folder, mien-check uses the source tree's expression library by default;
# installed, the copy in <prefix>/share/mien/expressions.
target_compile_definitions(mien-check PRIVATE MIEN_BUILD_TOOLS_DIR="${CMAKE_CURRENT_BINARY_DIR}"
                                              MIEN_SOURCE_EXPRESSIONS_DIR="${PROJECT_SOURCE_DIR}/expressions")

# The Blender export script lives beside the binary in the build tree and in
# <prefix>/share/mien once installed; mien-check looks in both (or $MIEN_BLENDER_EXPORT).
# It reads the Key's curves through the add-on's own reader, curves.py and compat.py (the same
# curves and between-key samples as the add-on's Check, on every Blender version), placed
# beside it as mien_curves.py and mien_compat.py.
configure_file(mien_check_export.py ${CMAKE_CURRENT_BINARY_DIR}/mien_check_export.py COPYONLY)
install(TARGETS mien-check RUNTIME DESTINATION bin)
install(FILES mien_check_export.py DESTINATION share/mien)
foreach(_module compat curves)
  configure_file(${PROJECT_SOURCE_DIR}/addon/mien/${_module}.py
                 ${CMAKE_CURRENT_BINARY_DIR}/mien_${_module}.py COPYONLY)
  install(FILES ${PROJECT_SOURCE_DIR}/addon/mien/${_module}.py DESTINATION share/mien
          RENAME mien_${_module}.py)
endforeach()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/expressions/ DESTINATION share/mien/expressions FILES_MATCHING PATTERN "*.toml")

# Command tests (tests/check/): run the built binary on the real captures.
if(MIEN_PORTABLE_BUILD)
  add_custom_command(TARGET mien-check POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:mien-check> ${MIEN_DIST_DIR}/$<TARGET_FILE_NAME:mien-check>
    VERBATIM)
elseif(EXISTS ${PROJECT_SOURCE_DIR}/tests/check/check_tests.cmake)
  include(${PROJECT_SOURCE_DIR}/tests/check/check_tests.cmake)
  include(${PROJECT_SOURCE_DIR}/tests/pipeline/pipeline_tests.cmake)
endif()
