#pragma once

// palm's page: one self-contained HTML file (nodes/tools/foxglove/web/index.html, embedded at
// build time) that palm_foxglove serves at GET / on its WebSocket port. The page connects back to
// that port with foxglove.websocket.v1 and draws the hand live (see the file's head).

#include <string_view>

namespace palm::foxglove {

std::string_view PageHtml();

}  // namespace palm::foxglove
