#include "nightsky/joint/joint_campaign.hpp"

#include <algorithm>
#include <sstream>

#include "nightsky/campaign/campaign_inputs.hpp"
#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/config/config.hpp"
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

/// `dir/session`, or `dir/s1+s2` for a night of several sessions.
std::string sessions_text(const JointCampaign& c, const JointCampaignMember& m) {
  std::string t = c.dirs[m.tracker] + "/";
  for (std::size_t i = 0; i < m.sessions.size(); ++i) t += (i ? "+" : "") + m.sessions[i].session;
  return t;
}

}  // namespace

std::vector<std::string> JointCampaignMember::captures() const {
  std::vector<std::string> all;
  for (const auto& s : sessions) all.insert(all.end(), s.captures.begin(), s.captures.end());
  return all;
}

JointCampaign group_joint_campaign(const std::vector<std::string>& dirs) {
  JointCampaign c;
  c.dirs = dirs;
  const auto fail = [&](int code, std::string why) {
    c.errors.push_back(std::move(why));
    c.exit_code = worse(c.exit_code, code);
  };
  // Each tracker's sessions in time order, joined into its nights.
  std::vector<JointCampaignMember> all;
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    std::vector<JointCampaignSession> sessions;
    for (const CampaignNightInput& n : group_campaign_inputs({dirs[k]})) {
      if (!n.error.empty()) {
        fail(n.exit_code, dirs[k] + ": " + n.session + ": " + n.error);
        continue;
      }
      JointCampaignSession session{n.session, n.captures, 0, 0};
      std::string error;
      for (std::size_t i = 0; i < n.captures.size() && error.empty(); ++i) {
        const auto s = span_of(n.captures[i]);
        if (!s) {
          error = s.error();
          continue;
        }
        session.first_ns = i == 0 ? s.value().first : std::min(session.first_ns, s.value().first);
        session.last_ns = i == 0 ? s.value().second : std::max(session.last_ns, s.value().second);
      }
      if (!error.empty()) {
        fail(kExitDataErr, dirs[k] + ": " + n.session + ": " + error);
        continue;
      }
      sessions.push_back(std::move(session));
    }
    std::stable_sort(sessions.begin(), sessions.end(),
                     [](const auto& a, const auto& b) { return a.first_ns < b.first_ns; });
    const std::size_t first_night = all.size();
    for (auto& s : sessions) {
      if (all.size() > first_night && s.first_ns <= all.back().last_ns + kJointSessionGapNs) {
        all.back().last_ns = std::max(all.back().last_ns, s.last_ns);
        all.back().sessions.push_back(std::move(s));
        continue;
      }
      JointCampaignMember m;
      m.tracker = k;
      m.session = s.session;
      m.input = s.captures.front();
      m.first_ns = s.first_ns;
      m.last_ns = s.last_ns;
      m.sessions.push_back(std::move(s));
      all.push_back(std::move(m));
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
      // Why: another tracker recorded close to it but not at the same time, or none did.
      const JointCampaignMember& m = g.front();
      std::string reason = "only " + dirs[m.tracker] +
                           " recorded: no other tracker's night within " +
                           std::to_string(kJointSessionGapNs / 3600000000000LL) + " h of it";
      for (const auto& o : all) {
        if (o.tracker == m.tracker || o.first_ns > m.last_ns + kJointSessionGapNs ||
            o.last_ns + kJointSessionGapNs < m.first_ns)
          continue;
        reason = "no overlap: " + dirs[o.tracker] + "/" + o.session + " recorded near it (" +
                 utc(o.first_ns) + " .. " + utc(o.last_ns) + ") but not at the same time";
        break;
      }
      c.unpaired.push_back({m, std::move(reason)});
      continue;
    }
    std::sort(g.begin(), g.end(),
              [](const auto& a, const auto& b) { return a.tracker < b.tracker; });
    JointCampaignNight night;
    night.members = g;
    c.nights.push_back(std::move(night));
  }
  return c;
}

void replay_joint_night(JointCampaign& c, JointCampaignNight& night, const JointOptions& options) {
  std::vector<std::vector<std::string>> inputs;
  for (const auto& m : night.members) inputs.push_back(m.captures());
  try {
    auto run = run_joint_nights(inputs, options);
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
  } catch (const ConfigError& e) {
    // --config and the flags were checked before: what fails is a recorded configuration.
    night.error = std::string("configuration error: ") + e.what();
    night.exit_code = kExitDataErr;
  }
  c.exit_code = worse(c.exit_code, night.exit_code);
}

JointCampaign run_joint_campaign(const std::vector<std::string>& dirs,
                                 const JointOptions& options) {
  JointCampaign c = group_joint_campaign(dirs);
  for (auto& night : c.nights) replay_joint_night(c, night, options);
  return c;
}

json make_joint_campaign_json(const JointCampaign& c) {
  json doc;
  doc["schema"] = "nightsky-joint-campaign/1";
  doc["inputs"] = c.dirs;
  const auto member = [](const JointCampaignMember& m) {
    json sessions = json::array();
    for (const auto& s : m.sessions)
      sessions.push_back({{"session", s.session},
                          {"inputs", s.captures},
                          {"first_utc", utc(s.first_ns)},
                          {"last_utc", utc(s.last_ns)}});
    return json{{"tracker", m.tracker},       {"session", m.session},
                {"input", m.input},           {"first_utc", utc(m.first_ns)},
                {"last_utc", utc(m.last_ns)}, {"sessions", sessions}};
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
  for (const auto& u : c.unpaired) {
    json j = member(u.member);
    j["reason"] = u.reason;
    doc["unpaired"].push_back(j);
  }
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
    for (const auto& m : n.members) o << " " << sessions_text(c, m);
    o << "\n";
    if (n.run) o << format_joint_text(*n.run);
    if (!n.error.empty()) o << "  not analysed: " << n.error << "\n";
  }
  for (const auto& u : c.unpaired)
    o << "\nunpaired: " << sessions_text(c, u.member) << " (" << utc(u.member.first_ns) << " .. "
      << utc(u.member.last_ns) << "): " << u.reason << "\n";
  for (const auto& e : c.errors) o << "\nnot analysed: " << e << "\n";
  return o.str();
}

}  // namespace nightsky
