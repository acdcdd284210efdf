# The page of `semform serve` (SERVE.md): our own HTML, JavaScript and CSS
# (web/src) and three.js, installed from the npm registry at build time
# (pinned by package-lock.json) into the build folder and vendored next to
# the page, so that nothing is fetched at run time. The same install holds
# playwright-core, which the browser tests drive Debian's chromium with.
set(SEMFORM_WEB_BUILD_DIR ${CMAKE_BINARY_DIR}/web-page CACHE INTERNAL "the built page of semform serve")
set(SEMFORM_WEB_DEPS_DIR ${CMAKE_BINARY_DIR}/web-deps CACHE INTERNAL "node_modules of the page and its tests")

find_program(SEMFORM_NPM npm)
if(NOT SEMFORM_NPM)
  message(WARNING "npm not found: semform serve will serve its API without the page (scripts/setup installs npm)")
  set(SEMFORM_WEB_PAGE OFF CACHE INTERNAL "")
  return()
endif()
set(SEMFORM_WEB_PAGE ON CACHE INTERNAL "")

set(stamp ${SEMFORM_WEB_DEPS_DIR}/node_modules/.semform-installed)
add_custom_command(
  OUTPUT ${stamp}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${SEMFORM_WEB_DEPS_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
          ${SEMFORM_WEB_DEPS_DIR}
  COMMAND ${SEMFORM_NPM} ci --silent --no-audit --no-fund --prefix ${SEMFORM_WEB_DEPS_DIR}
  COMMAND ${CMAKE_COMMAND} -E touch ${stamp}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "npm ci: three.js and playwright-core for the page of semform serve"
  VERBATIM)

set(three ${SEMFORM_WEB_DEPS_DIR}/node_modules/three)
set(vendor_files
  build/three.module.js build/three.core.js
  examples/jsm/controls/OrbitControls.js examples/jsm/loaders/GLTFLoader.js
  examples/jsm/utils/BufferGeometryUtils.js examples/jsm/utils/SkeletonUtils.js)
set(outputs)
foreach(f IN LISTS vendor_files)
  set(out ${SEMFORM_WEB_BUILD_DIR}/vendor/three/${f})
  add_custom_command(OUTPUT ${out} COMMAND ${CMAKE_COMMAND} -E copy ${three}/${f} ${out} DEPENDS ${stamp} VERBATIM)
  list(APPEND outputs ${out})
endforeach()
add_custom_command(OUTPUT ${SEMFORM_WEB_BUILD_DIR}/vendor/three/LICENSE
                   COMMAND ${CMAKE_COMMAND} -E copy ${three}/LICENSE ${SEMFORM_WEB_BUILD_DIR}/vendor/three/LICENSE
                   DEPENDS ${stamp} VERBATIM)
list(APPEND outputs ${SEMFORM_WEB_BUILD_DIR}/vendor/three/LICENSE)
file(GLOB page_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*)
foreach(src IN LISTS page_sources)
  get_filename_component(name ${src} NAME)
  set(out ${SEMFORM_WEB_BUILD_DIR}/${name})
  add_custom_command(OUTPUT ${out} COMMAND ${CMAKE_COMMAND} -E copy ${src} ${out} DEPENDS ${src} VERBATIM)
  list(APPEND outputs ${out})
endforeach()
add_custom_target(semform_web ALL DEPENDS ${outputs})
install(DIRECTORY ${SEMFORM_WEB_BUILD_DIR}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/semform/web)
