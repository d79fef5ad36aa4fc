# The hierarchy's levels as libraries (no DDS): planner (high), coordinator (mid), finger (low) and
# hand (the levels as message-in/message-out stages, the scenario, the in-process loop).
add_subdirectory(planner)
add_subdirectory(coordinator)
add_subdirectory(finger)
add_subdirectory(hand)
