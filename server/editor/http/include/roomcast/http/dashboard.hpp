#pragma once
// The dashboard page served at "/": one self-contained HTML file (inline CSS and script, no
// external resource), embedded into the library at build time from src/dashboard.html.
#include <string_view>

namespace roomcast::http {

std::string_view dashboardHtml();

}  // namespace roomcast::http
