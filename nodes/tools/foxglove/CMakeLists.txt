# palm_foxglove: palm's topics and a scene of the hand on the Foxglove WebSocket protocol.
#   palm_tools_foxglove_ws : the WebSocket server (websocketpp over standalone Asio, Debian's
#                            libwebsocketpp-dev and libasio-dev, header-only), built as C++17:
#                            websocketpp 0.8 does not compile as C++20 (template-ids on its
#                            constructors)
#   palm_tools_foxglove    : the protocol's messages and requests, the hand's scene (no DDS, no
#                            sockets)
#   palm_tools_foxglove_page: palm's page (web/index.html) as bytes, served at GET / by
#                            palm_foxglove
find_path(PALM_WEBSOCKETPP_INCLUDE websocketpp/server.hpp REQUIRED)
find_path(PALM_ASIO_INCLUDE asio.hpp REQUIRED)
find_package(Threads REQUIRED)

add_library(palm_tools_foxglove_ws STATIC src/ws_server.cc)
set_target_properties(palm_tools_foxglove_ws PROPERTIES CXX_STANDARD 17)
target_include_directories(palm_tools_foxglove_ws PUBLIC include)
target_include_directories(palm_tools_foxglove_ws SYSTEM PRIVATE ${PALM_WEBSOCKETPP_INCLUDE} ${PALM_ASIO_INCLUDE})
target_link_libraries(palm_tools_foxglove_ws PRIVATE Threads::Threads)

add_library(palm_tools_foxglove STATIC src/protocol.cc src/scene.cc)
target_include_directories(palm_tools_foxglove PUBLIC include)
target_link_libraries(palm_tools_foxglove PUBLIC palm_messages palm_sim PRIVATE palm_control_hand palm_common palm_warnings)

set(palm_page_cc ${CMAKE_CURRENT_BINARY_DIR}/palm_page.cc)
add_custom_command(OUTPUT ${palm_page_cc}
  COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/web/index.html -DOUT=${palm_page_cc}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/web/embed.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html ${CMAKE_CURRENT_SOURCE_DIR}/web/embed.cmake
  COMMENT "Embedding palm's page")
add_library(palm_tools_foxglove_page STATIC ${palm_page_cc})
target_include_directories(palm_tools_foxglove_page PUBLIC include)

if(PALM_WITH_DDS)
  add_executable(palm_foxglove foxglove_node.cc)
  target_link_libraries(palm_foxglove PRIVATE palm_tools_foxglove palm_tools_foxglove_ws palm_tools_foxglove_page palm_tools_record palm_version
                        palm_control_hand palm_transport palm_common palm_warnings)
endif()

if(BUILD_TESTING)
  add_executable(palm_foxglove_tests tests/protocol_test.cc tests/scene_test.cc)
  target_link_libraries(palm_foxglove_tests PRIVATE palm_tools_foxglove palm_control_hand GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_foxglove_tests PROPERTIES LABELS unit)
endif()
