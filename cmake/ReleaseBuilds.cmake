# The self-contained release builds of libmien for the platforms Blender ships on, made by
# tools/build-release.sh under this build folder (release/PLATFORM/dist/), and how the
# development build refers to their files.
#   cmake --build BUILD --target mien-release-builds   all four platforms

set(MIEN_RELEASE_PLATFORMS linux-x64 windows-x64 macos-arm64 macos-x64)
set(MIEN_RELEASE_DIR ${CMAKE_BINARY_DIR}/release)

# mien_release_library(VAR PLATFORM): the path of PLATFORM's release library.
function(mien_release_library var platform)
  if(platform STREQUAL "windows-x64")
    set(name mien.dll)
  elseif(platform MATCHES "^macos-")
    set(name libmien.dylib)
  else()
    set(name libmien.so)
  endif()
  set(${var} ${MIEN_RELEASE_DIR}/${platform}/dist/${name} PARENT_SCOPE)
endfunction()

# Always run: each platform's build is a Ninja build of its own, which does nothing (in about
# a second) when its sources did not change.
add_custom_target(mien-release-builds
  COMMAND ${CMAKE_COMMAND} -E env MIEN_BUILD_DIR=${CMAKE_BINARY_DIR}
          bash ${PROJECT_SOURCE_DIR}/tools/build-release.sh ${MIEN_RELEASE_PLATFORMS}
  COMMENT "Release builds of libmien for ${MIEN_RELEASE_PLATFORMS}"
  USES_TERMINAL
  VERBATIM)
