#pragma once
// The live view's page (daemon/sinks/web/), built into dnfkitd by
// daemon/sinks/web/embed.cmake.

#include <string_view>

namespace dnfkit::daemon::web_assets {
extern const std::string_view index_html;
extern const std::string_view view_js;
extern const std::string_view view_css;
extern const std::string_view refused_html;
}  // namespace dnfkit::daemon::web_assets
