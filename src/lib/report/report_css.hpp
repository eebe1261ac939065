// The report pages' style sheet and the start of every page (the night's page, report_html.cpp;
// the campaign pages, campaign_html.cpp and joint_campaign_html.cpp; the joint page,
// joint_html.cpp), so that they read alike.
#pragma once

#include <initializer_list>
#include <ostream>
#include <string_view>

namespace nightsky {

/// The inline CSS of the report pages (no external resources).
std::string_view report_page_css();
/// What the campaign pages add (campaign_html.cpp, joint_campaign_html.cpp): a night's section,
/// a failed row, a reason.
std::string_view campaign_page_css();

/// A page's start, the one scaffold of every report page: the doctype, the head (its title,
/// the style sheets in order, inline), the body's main element, the title as a heading and the
/// opening of the sub-title line (`<p class="sub">`, which the caller fills and closes).
void write_page_start(std::ostream& o, std::string_view title,
                      std::initializer_list<std::string_view> css);

}  // namespace nightsky
