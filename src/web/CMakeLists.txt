texforge_module(web DEPENDS core io PRIVATE_LIBS nlohmann_json::nlohmann_json)

# The viewer page (web/ in the source tree): esbuild bundles web/src/*.js with three.js from
# node_modules into one file, and texforge_web_page embeds it with index.html into the binary, so
# `texforge view` works from any folder and offline. Only the texforge executable links it.
set(TEXFORGE_ESBUILD ${PROJECT_SOURCE_DIR}/node_modules/.bin/esbuild)
if(NOT EXISTS ${TEXFORGE_ESBUILD})
  message(WARNING "${TEXFORGE_ESBUILD} not found: run 'npm ci' (scripts/setup does) before building texforge")
endif()
file(GLOB web_scripts CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/web/src/*.js)
set(TEXFORGE_WEB_BUNDLE ${CMAKE_CURRENT_BINARY_DIR}/viewer.js)
set(TEXFORGE_WEB_INDEX ${PROJECT_SOURCE_DIR}/web/index.html)
add_custom_command(OUTPUT ${TEXFORGE_WEB_BUNDLE}
  COMMAND bash ${PROJECT_SOURCE_DIR}/cmake/bundle_web.sh ${TEXFORGE_ESBUILD} ${PROJECT_SOURCE_DIR}/web/src/main.js ${TEXFORGE_WEB_BUNDLE}
  DEPENDS ${web_scripts} ${PROJECT_SOURCE_DIR}/cmake/bundle_web.sh ${PROJECT_SOURCE_DIR}/package-lock.json
  COMMENT "Bundling the viewer (esbuild)"
  VERBATIM)
# embed: a second bundle, <texforge-model> (web/src/embed.js), for `texforge view --export DIR --embed`.
set(TEXFORGE_EMBED_BUNDLE ${CMAKE_CURRENT_BINARY_DIR}/texforge-embed.js)
add_custom_command(OUTPUT ${TEXFORGE_EMBED_BUNDLE}
  COMMAND bash ${PROJECT_SOURCE_DIR}/cmake/bundle_web.sh ${TEXFORGE_ESBUILD} ${PROJECT_SOURCE_DIR}/web/src/embed.js ${TEXFORGE_EMBED_BUNDLE}
  DEPENDS ${web_scripts} ${PROJECT_SOURCE_DIR}/cmake/bundle_web.sh ${PROJECT_SOURCE_DIR}/package-lock.json
  COMMENT "Bundling the embeddable viewer (esbuild)"
  VERBATIM)
# Draco (issue 14): three.js's glTF Draco decoder (wrapper + wasm, from the npm package three, never
# in git) is embedded too; `texforge view` serves it and writes it into exports of Draco GLBs.
set(TEXFORGE_DRACO_DIR ${PROJECT_SOURCE_DIR}/node_modules/three/examples/jsm/libs/draco/gltf)
set(TEXFORGE_DRACO_WRAPPER ${TEXFORGE_DRACO_DIR}/draco_wasm_wrapper.js)
set(TEXFORGE_DRACO_WASM ${TEXFORGE_DRACO_DIR}/draco_decoder.wasm)
if(NOT EXISTS ${TEXFORGE_DRACO_WASM})
  message(WARNING "${TEXFORGE_DRACO_WASM} not found: run 'npm ci' (scripts/setup does) before building texforge")
endif()
configure_file(viewer_page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp @ONLY)
add_library(texforge_web_page STATIC ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp ${TEXFORGE_WEB_BUNDLE} ${TEXFORGE_EMBED_BUNDLE})
target_link_libraries(texforge_web_page PUBLIC texforge_web)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp PROPERTIES
  OBJECT_DEPENDS "${TEXFORGE_WEB_BUNDLE};${TEXFORGE_WEB_INDEX};${TEXFORGE_EMBED_BUNDLE};${TEXFORGE_DRACO_WRAPPER};${TEXFORGE_DRACO_WASM}")
