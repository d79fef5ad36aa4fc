# What every node executable shares: command line, logging, stop signals, timing, diagnostics.
add_library(palm_node STATIC src/node.cc)
target_include_directories(palm_node PUBLIC include)
target_link_libraries(palm_node PUBLIC palm_transport palm_messages PRIVATE palm_warnings)
