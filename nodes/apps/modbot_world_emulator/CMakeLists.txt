# palm_modbot_world_emulator: finger N's ModBot board on a pty, its motors being palm_world's
# simulated finger N (the device side of bridge/modbot/emulator with an external motor).
add_executable(palm_modbot_world_emulator main.cc)
target_link_libraries(palm_modbot_world_emulator PRIVATE palm_runtime_alloc_count palm_modbot_board_emulator
                                                         palm_runtime palm_control_hand palm_warnings)
