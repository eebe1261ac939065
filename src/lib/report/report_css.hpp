// The report's style sheet, shared by the night's page (report_html.cpp) and the campaign page
// (campaign_html.cpp, joint_campaign_html.cpp), so that they read alike.
#pragma once

#include <string_view>

namespace nightsky {

/// The inline CSS of the report pages (no external resources).
std::string_view report_page_css();
/// What the campaign pages add (campaign_html.cpp, joint_campaign_html.cpp): a night's section,
/// a failed row, a reason.
std::string_view campaign_page_css();

}  // namespace nightsky
