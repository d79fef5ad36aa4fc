# palm_finger: the node as a library (palm_finger_node, also run in one process by tests) and its main.
add_library(palm_finger_node STATIC finger_node.cc)
target_include_directories(palm_finger_node PUBLIC include)
target_link_libraries(palm_finger_node PUBLIC palm_runtime palm_control_hand palm_plant PRIVATE palm_warnings)
add_executable(palm_finger main.cc)
target_link_libraries(palm_finger PRIVATE palm_runtime_alloc_count palm_finger_node palm_plant_modbot palm_plant_dynamixel palm_warnings)
