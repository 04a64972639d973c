# The Blender add-on, laid out ready for Blender: the Python package addon/mien/, libmien.so in
# its lib/ folder (where addon/mien/engine.py looks for it) and the expression library in its
# expressions/ folder.
#
#   cmake --install BUILD [--prefix P]        P/share/mien/addon/mien            (component "addon")
#   cmake --build BUILD --target mien-addon   BUILD/stage/share/mien/addon/mien  (same layout, no root)
#   cmake --build BUILD --target install-blender-addon
#        copies the staged add-on into Blender's user add-on folder (the one `blender` itself
#        reports, e.g. ~/.config/blender/3.4/scripts/addons/mien), so `blender --addons mien`
#        enables it
#   cmake --build BUILD --target mien-addon-zip
#        BUILD/mien-<version>.zip with one folder mien/ inside: Edit > Preferences > Add-ons >
#        Install on Blender 3.x-4.1, Get Extensions > Install from Disk on 4.2+ (the folder
#        carries blender_manifest.toml)

set(MIEN_ADDON_INSTALL_DIR "share/mien/addon" CACHE STRING
  "Where `cmake --install` puts the add-on folder mien/, relative to the prefix")
set(MIEN_ADDON_STAGE ${CMAKE_BINARY_DIR}/stage)
set(MIEN_ADDON_STAGED_DIR ${MIEN_ADDON_STAGE}/${MIEN_ADDON_INSTALL_DIR}/mien)
set(MIEN_ADDON_ZIP ${CMAKE_BINARY_DIR}/mien-${PROJECT_VERSION}.zip)

install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/mien/
  DESTINATION ${MIEN_ADDON_INSTALL_DIR}/mien COMPONENT addon
  PATTERN "__pycache__" EXCLUDE PATTERN "*.pyc" EXCLUDE PATTERN "lib" EXCLUDE)
# The real file under its plain name: no symlinks (zip files and Blender's copy lose them).
install(FILES $<TARGET_FILE:mien> DESTINATION ${MIEN_ADDON_INSTALL_DIR}/mien/lib
  RENAME libmien.so COMPONENT addon)
if(EXISTS ${PROJECT_SOURCE_DIR}/expressions)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/expressions/
    DESTINATION ${MIEN_ADDON_INSTALL_DIR}/mien/expressions COMPONENT addon)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/lipsync/
    DESTINATION ${MIEN_ADDON_INSTALL_DIR}/mien/lipsync-maps COMPONENT addon)
endif()

# The staged copy (for Blender and the zip) drops the debug information (3 MB instead of 12).
set(MIEN_ADDON_STRIP_COMMAND)
if(CMAKE_STRIP)
  set(MIEN_ADDON_STRIP_COMMAND COMMAND ${CMAKE_STRIP} --strip-debug ${MIEN_ADDON_STAGED_DIR}/lib/libmien.so)
endif()
add_custom_target(mien-addon
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${MIEN_ADDON_STAGE}
  COMMAND ${CMAKE_COMMAND} --install ${CMAKE_BINARY_DIR} --prefix ${MIEN_ADDON_STAGE}
          --component addon
  ${MIEN_ADDON_STRIP_COMMAND}
  COMMENT "Staging the Blender add-on in ${MIEN_ADDON_STAGED_DIR}"
  VERBATIM)
add_dependencies(mien-addon mien)

add_custom_target(mien-addon-zip
  COMMAND ${CMAKE_COMMAND} -E rm -f ${MIEN_ADDON_ZIP}
  COMMAND ${CMAKE_COMMAND} -E tar cf ${MIEN_ADDON_ZIP} --format=zip mien
  WORKING_DIRECTORY ${MIEN_ADDON_STAGE}/${MIEN_ADDON_INSTALL_DIR}
  COMMENT "Packing ${MIEN_ADDON_ZIP}"
  VERBATIM)
add_dependencies(mien-addon-zip mien-addon)

find_program(BLENDER_EXECUTABLE blender DOC "Blender, for install-blender-addon and the tests")
if(BLENDER_EXECUTABLE)
  add_custom_target(install-blender-addon
    COMMAND ${BLENDER_EXECUTABLE} -b --factory-startup --python-exit-code 1
            --python ${PROJECT_SOURCE_DIR}/tools/install_blender_addon.py -- ${MIEN_ADDON_STAGED_DIR}
    COMMENT "Installing the add-on into Blender's user add-on folder"
    VERBATIM)
  add_dependencies(install-blender-addon mien-addon)
endif()

# The demo, end to end, as a test: tools/demo.sh on this build, with the add-on installed into a
# scratch user-scripts folder (nothing is written to ~/.config). It fails when the demo's own
# animation violates its requirements, when the reopened .blend lost Mien's state, or when an
# output is missing.
if(BLENDER_EXECUTABLE)
  set(_demo ${CMAKE_BINARY_DIR}/demo-test)
  foreach(d scripts config tmp)
    file(MAKE_DIRECTORY ${_demo}/${d})
  endforeach()
  add_test(NAME demo.end_to_end COMMAND bash ${PROJECT_SOURCE_DIR}/tools/demo.sh)
  set_tests_properties(demo.end_to_end PROPERTIES
    LABELS "demo;blender" TIMEOUT 900 RUN_SERIAL TRUE
    ENVIRONMENT "MIEN_SKIP_DEPS=1;MIEN_BUILD_DIR=${CMAKE_BINARY_DIR};MIEN_DEMO_OUT=${_demo}/out;BLENDER_USER_SCRIPTS=${_demo}/scripts;BLENDER_USER_CONFIG=${_demo}/config;TMPDIR=${_demo}/tmp")
endif()

# The same demo on each bpy build (tests/bpy/versions.txt), through its launcher.
include(${PROJECT_SOURCE_DIR}/tests/bpy/bpy.cmake)
foreach(label ${MIEN_BPY_LABELS})
  if(NOT MIEN_BPY_${label}_FOUND)
    mien_bpy_missing_test(demo.end_to_end.${label} ${label})
    continue()
  endif()
  set(_demo ${CMAKE_BINARY_DIR}/demo-test-${label})
  foreach(d scripts config tmp)
    file(MAKE_DIRECTORY ${_demo}/${d})
  endforeach()
  add_test(NAME demo.end_to_end.${label} COMMAND bash ${PROJECT_SOURCE_DIR}/tools/demo.sh)
  set_tests_properties(demo.end_to_end.${label} PROPERTIES
    LABELS "demo;blender;bpy;${label}" TIMEOUT 900 PROCESSORS 2 RESOURCE_LOCK mien_build_tree
    ENVIRONMENT "MIEN_SKIP_DEPS=1;MIEN_BUILD_DIR=${CMAKE_BINARY_DIR};MIEN_BLENDER=${MIEN_BPY_${label}_BLENDER};MIEN_DEMO_OUT=${_demo}/out;BLENDER_USER_SCRIPTS=${_demo}/scripts;BLENDER_USER_CONFIG=${_demo}/config;TMPDIR=${_demo}/tmp")
endforeach()

# Blender extensions (4.2+), one zip per platform, each with only its own library (from the
# release builds, cmake/ReleaseBuilds.cmake) and a manifest naming only its platform:
#   cmake --build BUILD --target mien-extension-zips
#        BUILD/mien-<version>-linux-x64.zip, -windows-x64, -macos-arm64, -macos-x64
# Get Extensions > Install from Disk on 4.2+, or `blender --command extension install-file`.
# The same target packs BUILD/mien-<version>-all-platforms.zip: one folder mien/ with every
# platform's library (both macOS ones in one universal libmien.dylib), for Blender 3.4-4.1's
# Install Add-on, and taken by 4.2+'s Install from Disk too.
set(_zips)
set(_all_libraries)
set(_all_names)
foreach(platform ${MIEN_RELEASE_PLATFORMS})
  mien_release_library(_library ${platform})
  get_filename_component(_library_name ${_library} NAME)
  set(_zip ${CMAKE_BINARY_DIR}/mien-${PROJECT_VERSION}-${platform}.zip)
  list(APPEND _zips COMMAND ${CMAKE_COMMAND} -DADDON_DIR=${CMAKE_CURRENT_SOURCE_DIR}/mien
       -DEXPRESSIONS_DIR=${PROJECT_SOURCE_DIR}/expressions -DLIBRARIES=${_library}
       -DLIBRARY_NAMES=${_library_name} -DPLATFORMS=${platform}
       -DSTAGE=${CMAKE_BINARY_DIR}/extension-stage/${platform} -DZIP=${_zip}
       -P ${PROJECT_SOURCE_DIR}/cmake/ExtensionZip.cmake)
  if(NOT platform MATCHES "^macos-")
    list(APPEND _all_libraries ${_library})
    list(APPEND _all_names ${_library_name})
  endif()
endforeach()

find_program(MIEN_LLVM_LIPO NAMES llvm-lipo llvm-lipo-14 PATHS /usr/lib/llvm-14/bin
             DOC "llvm-lipo (Debian's llvm), for the universal macOS library of the all-platforms zip")
if(MIEN_LLVM_LIPO)
  mien_release_library(_mac_arm macos-arm64)
  mien_release_library(_mac_x64 macos-x64)
  set(MIEN_UNIVERSAL_DYLIB ${MIEN_RELEASE_DIR}/macos-universal/libmien.dylib)
  list(APPEND _all_libraries ${MIEN_UNIVERSAL_DYLIB})
  list(APPEND _all_names libmien.dylib)
  set(MIEN_ALL_PLATFORMS_ZIP ${CMAKE_BINARY_DIR}/mien-${PROJECT_VERSION}-all-platforms.zip)
  list(JOIN _all_libraries "|" _libraries_arg)
  list(JOIN _all_names "|" _names_arg)
  list(JOIN MIEN_RELEASE_PLATFORMS "|" _platforms_arg)
  list(APPEND _zips
       COMMAND ${CMAKE_COMMAND} -E make_directory ${MIEN_RELEASE_DIR}/macos-universal
       COMMAND ${MIEN_LLVM_LIPO} -create ${_mac_arm} ${_mac_x64} -output ${MIEN_UNIVERSAL_DYLIB}
       COMMAND ${CMAKE_COMMAND} -DADDON_DIR=${CMAKE_CURRENT_SOURCE_DIR}/mien
       -DEXPRESSIONS_DIR=${PROJECT_SOURCE_DIR}/expressions "-DLIBRARIES=${_libraries_arg}"
       "-DLIBRARY_NAMES=${_names_arg}" "-DPLATFORMS=${_platforms_arg}" -DFOLDER=mien
       -DSTAGE=${CMAKE_BINARY_DIR}/extension-stage/all-platforms -DZIP=${MIEN_ALL_PLATFORMS_ZIP}
       -P ${PROJECT_SOURCE_DIR}/cmake/ExtensionZip.cmake)
else()
  message(WARNING "llvm-lipo not found (Debian's llvm, tools/install-deps.sh): "
                  "mien-extension-zips packs no all-platforms zip")
endif()
add_custom_target(mien-extension-zips ${_zips}
  COMMENT "Packing the extension zips mien-${PROJECT_VERSION}-<platform>.zip and -all-platforms.zip"
  VERBATIM)
add_dependencies(mien-extension-zips mien-release-builds)
