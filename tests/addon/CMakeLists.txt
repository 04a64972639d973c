# The add-on's pure-Python parts, with the system python3 and pytest, outside Blender:
#   addon.native_library  finding and loading the library, on the real release libraries of
#                         every platform (those of other platforms are the wrong-architecture
#                         and wrong-system cases)
#   addon.version         bl_info, blender_manifest.toml and the project's version agree
#   addon.layout          the paths docs/design.md names exist; modules and functions stay small
#   addon.cp_map          the CP-to-channel map of a session (ranges and single ids)
#   addon.keydiff         what an edit did, from two key arrays, against key-by-key comparison
include(${PROJECT_SOURCE_DIR}/cmake/SystemPytest.cmake)

mien_system_pytest(addon.native_library ${CMAKE_CURRENT_SOURCE_DIR}/test_native_library.py
  LABEL addon FIXTURES mien_release
  ENVIRONMENT MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR} MIEN_RELEASE_DIR=${MIEN_RELEASE_DIR}
              MIEN_DEV_LIBRARY=$<TARGET_FILE:mien>)
mien_system_pytest(addon.version ${CMAKE_CURRENT_SOURCE_DIR}/test_version.py
  LABEL addon
  ENVIRONMENT MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR} MIEN_PROJECT_VERSION=${PROJECT_VERSION})
mien_system_pytest(addon.layout ${CMAKE_CURRENT_SOURCE_DIR}/test_layout.py
  LABEL addon ENVIRONMENT MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR})
mien_system_pytest(addon.cp_map ${CMAKE_CURRENT_SOURCE_DIR}/test_cp_map.py
  LABEL addon ENVIRONMENT MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR})
mien_system_pytest(addon.keydiff ${CMAKE_CURRENT_SOURCE_DIR}/test_keydiff.py
  LABEL addon ENVIRONMENT MIEN_SOURCE_DIR=${PROJECT_SOURCE_DIR})
