# Packs one add-on zip: the add-on's files, the expression library, the given libraries in
# lib/, and its blender_manifest.toml saying the platforms those libraries are for. Run by
# addon/CMakeLists.txt:
#   cmake -DADDON_DIR=addon/mien -DEXPRESSIONS_DIR=expressions -DLIBRARIES="FILE|..."
#         -DLIBRARY_NAMES="libmien.so|..." -DPLATFORMS="linux-x64|..." -DSTAGE=DIR -DZIP=FILE
#         [-DFOLDER=mien] -P ExtensionZip.cmake
# Lists are separated by "|": a custom command would split a ";" list into arguments.
# Without FOLDER the files sit at the top of the zip (a Blender 4.2+ extension); with it they
# sit in one folder of that name, which Blender 3.x-4.1's Install Add-on needs and 4.2+'s
# Install from Disk also takes.

foreach(var ADDON_DIR EXPRESSIONS_DIR LIBRARIES LIBRARY_NAMES PLATFORMS STAGE ZIP)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "ExtensionZip.cmake: -D${var}=... is missing")
  endif()
endforeach()
foreach(var LIBRARIES LIBRARY_NAMES PLATFORMS)
  string(REPLACE "|" ";" ${var} "${${var}}")
endforeach()
list(LENGTH LIBRARIES library_count)
list(LENGTH LIBRARY_NAMES name_count)
if(NOT library_count EQUAL name_count)
  message(FATAL_ERROR "ExtensionZip.cmake: ${library_count} LIBRARIES but ${name_count} LIBRARY_NAMES")
endif()

file(REMOVE_RECURSE "${STAGE}")
set(root "${STAGE}")
if(DEFINED FOLDER AND NOT FOLDER STREQUAL "")
  set(root "${STAGE}/${FOLDER}")
endif()
file(COPY "${ADDON_DIR}/" DESTINATION "${root}"
  PATTERN "__pycache__" EXCLUDE PATTERN "*.pyc" EXCLUDE PATTERN "lib" EXCLUDE)
file(COPY "${EXPRESSIONS_DIR}/" DESTINATION "${root}/expressions")
if(EXISTS "${EXPRESSIONS_DIR}/../lipsync")
  file(COPY "${EXPRESSIONS_DIR}/../lipsync/" DESTINATION "${root}/lipsync-maps")  # the lip-sync mappings
endif()
file(MAKE_DIRECTORY "${root}/lib")
foreach(library name IN ZIP_LISTS LIBRARIES LIBRARY_NAMES)
  if(NOT EXISTS "${library}")
    message(FATAL_ERROR "${library} does not exist: build it with tools/build-release.sh")
  endif()
  file(COPY_FILE "${library}" "${root}/lib/${name}")
endforeach()

# The manifest in the repository lists the development platform; each zip says its own.
set(manifest "${root}/blender_manifest.toml")
file(READ "${manifest}" text)
string(REGEX MATCHALL "\nplatforms = \\[[^]\n]*\\]" lines "\n${text}")
list(LENGTH lines count)
if(NOT count EQUAL 1)
  message(FATAL_ERROR "${ADDON_DIR}/blender_manifest.toml must have exactly one line "
                      "'platforms = [...]' (found ${count})")
endif()
list(JOIN PLATFORMS "\", \"" quoted)
string(REGEX REPLACE "(^|\n)platforms = \\[[^]\n]*\\]" "\\1platforms = [\"${quoted}\"]" text "${text}")
file(WRITE "${manifest}" "${text}")

file(GLOB entries RELATIVE "${STAGE}" "${STAGE}/*")
list(SORT entries)
file(REMOVE "${ZIP}")
execute_process(COMMAND ${CMAKE_COMMAND} -E tar cf "${ZIP}" --format=zip ${entries}
                WORKING_DIRECTORY "${STAGE}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "packing ${ZIP} failed")
endif()
list(JOIN LIBRARY_NAMES ", lib/" shown)
message(STATUS "${ZIP}: ${PLATFORMS}, lib/${shown}")
