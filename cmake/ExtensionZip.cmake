# Packs one Blender extension zip (4.2+) for one platform: the add-on's files at the top of
# the zip, its blender_manifest.toml saying only this platform, the expression library, and
# only this platform's library in lib/. Run by addon/CMakeLists.txt:
#   cmake -DADDON_DIR=addon/mien -DEXPRESSIONS_DIR=expressions -DLIBRARY=FILE
#         -DLIBRARY_NAME=libmien.so -DPLATFORM=linux-x64 -DSTAGE=DIR -DZIP=FILE -P ExtensionZip.cmake

foreach(var ADDON_DIR EXPRESSIONS_DIR LIBRARY LIBRARY_NAME PLATFORM STAGE ZIP)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "ExtensionZip.cmake: -D${var}=... is missing")
  endif()
endforeach()
if(NOT EXISTS "${LIBRARY}")
  message(FATAL_ERROR "${LIBRARY} does not exist: build it with tools/build-release.sh ${PLATFORM}")
endif()

file(REMOVE_RECURSE "${STAGE}")
file(COPY "${ADDON_DIR}/" DESTINATION "${STAGE}"
  PATTERN "__pycache__" EXCLUDE PATTERN "*.pyc" EXCLUDE PATTERN "lib" EXCLUDE)
file(COPY "${EXPRESSIONS_DIR}/" DESTINATION "${STAGE}/expressions")
file(MAKE_DIRECTORY "${STAGE}/lib")
file(COPY_FILE "${LIBRARY}" "${STAGE}/lib/${LIBRARY_NAME}")

# The manifest in the repository lists the development platform; each zip says its own.
set(manifest "${STAGE}/blender_manifest.toml")
file(READ "${manifest}" text)
string(REGEX MATCHALL "\nplatforms = \\[[^]\n]*\\]" lines "\n${text}")
list(LENGTH lines count)
if(NOT count EQUAL 1)
  message(FATAL_ERROR "${ADDON_DIR}/blender_manifest.toml must have exactly one line "
                      "'platforms = [...]' (found ${count})")
endif()
string(REGEX REPLACE "(^|\n)platforms = \\[[^]\n]*\\]" "\\1platforms = [\"${PLATFORM}\"]" text "${text}")
file(WRITE "${manifest}" "${text}")

file(GLOB entries RELATIVE "${STAGE}" "${STAGE}/*")
list(SORT entries)
file(REMOVE "${ZIP}")
execute_process(COMMAND ${CMAKE_COMMAND} -E tar cf "${ZIP}" --format=zip ${entries}
                WORKING_DIRECTORY "${STAGE}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "packing ${ZIP} failed")
endif()
message(STATUS "${ZIP}: ${PLATFORM}, lib/${LIBRARY_NAME}")
