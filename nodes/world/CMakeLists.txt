add_executable(palm_world world_node.cc)
target_link_libraries(palm_world PRIVATE palm_node palm_hand palm_warnings)
