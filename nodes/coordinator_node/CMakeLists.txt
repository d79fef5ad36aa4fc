# The executable is palm_coordinator; the target name palm_coordinator is the level library's.
add_executable(palm_coordinator_node coordinator_node.cc)
set_target_properties(palm_coordinator_node PROPERTIES OUTPUT_NAME palm_coordinator)
target_link_libraries(palm_coordinator_node PRIVATE palm_node palm_hand palm_warnings)
