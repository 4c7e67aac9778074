# The web console (README.md here): the kinema_web node's library (the topics bridged to pages
# over HTTP and WebSocket with Boost.Beast) and the page (page/: three.js, uPlot from npm).
kinema_library(web
  SOURCES command_forwarder.cc page_messages.cc pose_encoder.cc scene_message.cc topic_bridge.cc
          web_config.cc web_node.cc web_server.cc
  PUBLIC_DEPS kinema::msgs kinema::runtime kinema::retarget
  PRIVATE_DEPS mujoco::mujoco nlohmann_json::nlohmann_json Boost::headers Threads::Threads)

# The page's files and the npm packages' files it loads, in the folder the node serves
# (share/kinema/web beside bin/ or nodes/). The packages are installed by launch/setup.sh
# (npm ci, web/page/package-lock.json).
set(KINEMA_WEB_ROOT ${PROJECT_BINARY_DIR}/share/kinema/web)
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/page/node_modules/three/package.json)
  message(FATAL_ERROR "web/page/node_modules is missing (the page's three.js and uPlot): run "
                      "launch/setup.sh, or npm ci in web/page")
endif()
add_custom_target(web_page ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/page -DDESTINATION=${KINEMA_WEB_ROOT}
          -P ${PROJECT_SOURCE_DIR}/cmake/KinemaCopyWebPage.cmake
  COMMENT "Copying the web console's page to ${KINEMA_WEB_ROOT}")
install(DIRECTORY ${KINEMA_WEB_ROOT} DESTINATION ${CMAKE_INSTALL_DATADIR}/kinema)
