#include "nightsky/joint/joint_campaign.hpp"

#include <algorithm>
#include <sstream>

#include "nightsky/campaign/campaign_inputs.hpp"
#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/core/exit_codes.hpp"
#include "nightsky/joint/joint_json.hpp"

namespace nightsky {

namespace {

using json = nlohmann::json;

/// The time tags of a capture's first and last tx/rx record; an error names the file.
Expected<std::pair<std::int64_t, std::int64_t>, std::string> span_of(const std::string& path) {
  auto r = CaptureReader::open(path);
  if (!r) return Unexpected{r.error().to_string()};
  CaptureRecord rec;
  std::optional<std::int64_t> first;
  std::int64_t last = 0;
  for (;;) {
    auto more = r.value().next(rec);
    if (!more) return Unexpected{more.error().to_string()};
    if (!more.value()) break;
    if (rec.dir != CaptureRecord::Dir::tx && rec.dir != CaptureRecord::Dir::rx) continue;
    if (!first) first = rec.t_ns;
    last = std::max(last, rec.t_ns);
  }
  if (!first) return Unexpected{path + ": no tx/rx record: an empty night"};
  return std::pair{*first, last};
}

std::string utc(std::int64_t ns) {
  return format_utc_iso(UtcNs{ns});
}

/// The campaign's order of exit statuses (docs/campaign-json.md): 65 over 66 over 74.
int worse(int a, int b) {
  const auto rank = [](int c) { return c == kExitDataErr ? 3 : c == kExitNoInput ? 2 : c ? 1 : 0; };
  return rank(b) > rank(a) ? b : a;
}

}  // namespace

JointCampaign run_joint_campaign(const std::vector<std::string>& dirs,
                                 const JointOptions& options) {
  JointCampaign c;
  c.dirs = dirs;
  const auto fail = [&](int code, std::string why) {
    c.errors.push_back(std::move(why));
    c.exit_code = worse(c.exit_code, code);
  };
  std::vector<JointCampaignMember> all;
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    for (const CampaignNightInput& n : group_campaign_inputs({dirs[k]})) {
      if (!n.error.empty()) {
        fail(n.exit_code, dirs[k] + ": " + n.session + ": " + n.error);
        continue;
      }
      if (n.captures.size() != 1) {
        fail(kExitDataErr, dirs[k] + ": " + n.session + ": a night split over " +
                               std::to_string(n.captures.size()) +
                               " captures: --joint takes one capture per tracker and night");
        continue;
      }
      const auto s = span_of(n.captures.front());
      if (!s) {
        fail(kExitDataErr, dirs[k] + ": " + n.session + ": " + s.error());
        continue;
      }
      all.push_back({k, n.session, n.captures.front(), s.value().first, s.value().second});
    }
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
    return a.first_ns != b.first_ns ? a.first_ns < b.first_ns : a.tracker < b.tracker;
  });
  // Sweep in time: a night joins the group it overlaps unless its tracker is already in it.
  std::vector<std::vector<JointCampaignMember>> groups;
  std::int64_t group_last = 0;
  for (const auto& m : all) {
    const bool joins =
        !groups.empty() && m.first_ns <= group_last &&
        std::none_of(groups.back().begin(), groups.back().end(),
                     [&](const JointCampaignMember& x) { return x.tracker == m.tracker; });
    if (!joins) {
      groups.emplace_back();
      group_last = m.last_ns;
    }
    groups.back().push_back(m);
    group_last = std::max(group_last, m.last_ns);
  }
  for (auto& g : groups) {
    if (g.size() < 2) {
      c.unpaired.push_back(g.front());
      continue;
    }
    std::sort(g.begin(), g.end(),
              [](const auto& a, const auto& b) { return a.tracker < b.tracker; });
    JointCampaignNight night;
    night.members = g;
    std::vector<std::string> inputs;
    for (const auto& m : g) inputs.push_back(m.input);
    auto run = run_joint(inputs, options);
    if (!run) {
      night.error = run.error();
      night.exit_code = kExitDataErr;
    } else {
      night.run = std::move(run.value());
      if (!night.run->figures) {
        night.error = "fewer than 2 paired epochs: no joint figures";
        night.exit_code = kExitDataErr;
      }
    }
    c.exit_code = worse(c.exit_code, night.exit_code);
    c.nights.push_back(std::move(night));
  }
  return c;
}

json make_joint_campaign_json(const JointCampaign& c) {
  json doc;
  doc["schema"] = "nightsky-joint-campaign/1";
  doc["inputs"] = c.dirs;
  const auto member = [](const JointCampaignMember& m) {
    return json{{"tracker", m.tracker},
                {"session", m.session},
                {"input", m.input},
                {"first_utc", utc(m.first_ns)},
                {"last_utc", utc(m.last_ns)}};
  };
  json nights = json::array();
  for (const auto& n : c.nights) {
    json j;
    j["members"] = json::array();
    for (const auto& m : n.members) j["members"].push_back(member(m));
    j["joint"] = n.run ? make_joint_json(*n.run) : json(nullptr);
    j["error"] = n.error.empty() ? json(nullptr) : json(n.error);
    nights.push_back(j);
  }
  doc["nights"] = nights;
  doc["unpaired"] = json::array();
  for (const auto& m : c.unpaired) doc["unpaired"].push_back(member(m));
  doc["errors"] = c.errors;
  return doc;
}

std::string format_joint_campaign_text(const JointCampaign& c) {
  std::ostringstream o;
  o << "joint campaign  " << c.dirs.size() << " trackers, " << c.nights.size() << " joint nights, "
    << c.unpaired.size() << " unpaired\n";
  std::size_t i = 0;
  for (const auto& n : c.nights) {
    o << "\n== night " << ++i << ":";
    for (const auto& m : n.members) o << " " << c.dirs[m.tracker] << "/" << m.session;
    o << "\n";
    if (n.run) o << format_joint_text(*n.run);
    if (!n.error.empty()) o << "  not analysed: " << n.error << "\n";
  }
  for (const auto& m : c.unpaired)
    o << "\nunpaired: " << c.dirs[m.tracker] << "/" << m.session << " (" << utc(m.first_ns)
      << " .. " << utc(m.last_ns) << "): no other tracker's night overlaps it\n";
  for (const auto& e : c.errors) o << "\nnot analysed: " << e << "\n";
  return o.str();
}

}  // namespace nightsky
