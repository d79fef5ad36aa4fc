# palm_finger: the node as a library (palm_apps_finger, also run in one process by tests) and its main.
add_library(palm_apps_finger STATIC finger_node.cc)
target_include_directories(palm_apps_finger PUBLIC include)
target_link_libraries(palm_apps_finger PUBLIC palm_runtime palm_control_hand palm_plant PRIVATE palm_warnings)
add_executable(palm_finger main.cc)
target_link_libraries(palm_finger PRIVATE palm_runtime_alloc_count palm_apps_finger palm_plant_modbot
                                          palm_plant_dynamixel palm_warnings)
