# The web console (web/README.md): its library part by part, the server over real sockets on
# loopback, the forwarder against a real command server, and kinema_web as a process.
# web_client.cc is the tests' HTTP and WebSocket client, the only test file that includes
# Boost.Beast (slow to compile): compiled once, linked by the tests that talk to a server.
add_library(web_test_client STATIC web_client.cc)
target_link_libraries(web_test_client PRIVATE kinema_build_flags Boost::headers Threads::Threads)
target_include_directories(web_test_client PUBLIC ${PROJECT_SOURCE_DIR})

foreach(test IN ITEMS web_config_test page_messages_test scene_message_test pose_encoder_test
                      topic_bridge_test)
  kinema_test(web/${test} LIBS kinema::web nlohmann_json::nlohmann_json LABELS unit)
endforeach()
kinema_test(web/command_forwarder_test LIBS kinema::web LABELS integration)
kinema_test(web/web_server_test LIBS kinema::web web_test_client nlohmann_json::nlohmann_json
            LABELS integration)
kinema_test(web/web_node_test LIBS kinema::web web_test_client nlohmann_json::nlohmann_json
            LABELS integration BINS kinema_web)

# The console in headless Chromium on the real pipeline (the G1, the default model, the web
# node): tests/web/console_browser_test.mjs. Alone (it measures the page's frame rate); its
# screenshot and figures go to test-artifacts/.
find_program(KINEMA_NODE node REQUIRED)
add_test(NAME WebConsoleInBrowser
         COMMAND ${KINEMA_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/console_browser_test.mjs
                 ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/test-artifacts)
set_tests_properties(WebConsoleInBrowser PROPERTIES LABELS integration TIMEOUT 400 RUN_SERIAL TRUE)
