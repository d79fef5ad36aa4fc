# palm_coordinator: the node as a library (palm_coordinator_node_lib) and its main. The executable's
# target is palm_coordinator_node (palm_control_coordinator is the level library's), its file palm_coordinator.
add_library(palm_coordinator_node_lib STATIC coordinator_node.cc)
target_include_directories(palm_coordinator_node_lib PUBLIC include)
target_link_libraries(palm_coordinator_node_lib PUBLIC palm_runtime palm_control_hand PRIVATE palm_warnings)
add_executable(palm_coordinator_node main.cc)
set_target_properties(palm_coordinator_node PROPERTIES OUTPUT_NAME palm_coordinator)
target_link_libraries(palm_coordinator_node PRIVATE palm_runtime_alloc_count palm_coordinator_node_lib palm_warnings)
