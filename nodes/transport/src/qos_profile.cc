#include "qos_profile.h"

#include <tinyxml2.h>

#include <cstdlib>
#include <stdexcept>
#include <string_view>

namespace palm::transport::detail {
namespace {

using tinyxml2::XMLElement;

[[noreturn]] void Fail(const std::string& file, const XMLElement* at, const std::string& what) {
  throw std::runtime_error(file + ":" + std::to_string(at ? at->GetLineNum() : 0) + ": " + what);
}

std::string_view Text(const std::string& file, const XMLElement* e) {
  const char* t = e->GetText();
  if (t == nullptr) Fail(file, e, std::string("<") + e->Name() + "> is empty");
  return t;
}

double ParseNumber(const std::string& file, const XMLElement* e) {
  const std::string text(Text(file, e));
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !(value >= 0.0)) {
    Fail(file, e, "<" + std::string(e->Name()) + "> is not a non-negative number: '" + text + "'");
  }
  return value;
}

// <sec>S</sec><nanosec>N</nanosec>, either optional, or the text DURATION_INFINITY.
double ParseDuration(const std::string& file, const XMLElement* e) {
  if (e->GetText() != nullptr && std::string_view(e->GetText()) == "DURATION_INFINITY") {
    return kInfinite;
  }
  double seconds = 0.0;
  for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    const std::string_view name = c->Name();
    if (name == "sec") {
      if (std::string_view(Text(file, c)) == "DURATION_INFINITY") return kInfinite;
      seconds += ParseNumber(file, c);
    } else if (name == "nanosec") {
      seconds += ParseNumber(file, c) * 1e-9;
    } else {
      Fail(file, c, "unexpected <" + std::string(name) + "> in a duration");
    }
  }
  return seconds;
}

const XMLElement* Only(const std::string& file, const XMLElement* parent, const char* name) {
  const XMLElement* e = parent->FirstChildElement(name);
  if (e == nullptr)
    Fail(file, parent, std::string("<") + parent->Name() + "> lacks <" + name + ">");
  return e;
}

void ParseKind(const std::string& file, const XMLElement* policy, std::string_view yes,
               std::string_view no, bool* out) {
  const XMLElement* kind = Only(file, policy, "kind");
  const std::string_view k = Text(file, kind);
  if (k == yes) {
    *out = true;
  } else if (k == no) {
    *out = false;
  } else {
    Fail(file, kind,
         "<" + std::string(policy->Name()) + "> kind '" + std::string(k) + "' is not " +
             std::string(yes) + " or " + std::string(no));
  }
}

EndpointQos ParseEndpoint(const std::string& file, const XMLElement* profile) {
  EndpointQos q;
  for (const XMLElement* part = profile->FirstChildElement(); part;
       part = part->NextSiblingElement()) {
    const std::string_view part_name = part->Name();
    if (part_name == "topic") {
      for (const XMLElement* t = part->FirstChildElement(); t; t = t->NextSiblingElement()) {
        const std::string_view name = t->Name();
        if (name == "historyQos") {
          ParseKind(file, t, "KEEP_ALL", "KEEP_LAST", &q.keep_all);
          if (const XMLElement* depth = t->FirstChildElement("depth")) {
            q.depth = static_cast<int>(ParseNumber(file, depth));
            if (q.depth < 1) Fail(file, depth, "history depth must be at least 1");
          }
        } else if (name == "resourceLimitsQos") {
          for (const XMLElement* r = t->FirstChildElement(); r; r = r->NextSiblingElement()) {
            const std::string_view limit = r->Name();
            const int value = static_cast<int>(ParseNumber(file, r));
            if (limit == "max_samples") {
              q.max_samples = value;
            } else if (limit == "max_instances") {
              q.max_instances = value;
            } else if (limit == "max_samples_per_instance") {
              q.max_samples_per_instance = value;
            } else {
              Fail(file, r, "unsupported resource limit <" + std::string(limit) + ">");
            }
          }
        } else {
          Fail(file, t, "unsupported <topic> element <" + std::string(name) + ">");
        }
      }
    } else if (part_name == "times") {
      // Fast DDS's reliability timers (heartbeat, ACKNACK and NACK delays): a protocol tuning of
      // that vendor with no counterpart to apply on the others.
    } else if (part_name == "qos") {
      for (const XMLElement* p = part->FirstChildElement(); p; p = p->NextSiblingElement()) {
        const std::string_view name = p->Name();
        if (name == "reliability") {
          ParseKind(file, p, "RELIABLE", "BEST_EFFORT", &q.reliable);
          if (const XMLElement* b = p->FirstChildElement("max_blocking_time")) {
            q.max_blocking_s = ParseDuration(file, b);
          }
        } else if (name == "durability") {
          ParseKind(file, p, "TRANSIENT_LOCAL", "VOLATILE", &q.transient_local);
        } else if (name == "deadline") {
          q.deadline_s = ParseDuration(file, Only(file, p, "period"));
        } else if (name == "liveliness") {
          ParseKind(file, p, "MANUAL_BY_TOPIC", "AUTOMATIC", &q.manual_by_topic);
          if (const XMLElement* lease = p->FirstChildElement("lease_duration")) {
            q.liveliness_lease_s = ParseDuration(file, lease);
          }
        } else if (name == "ownership") {
          ParseKind(file, p, "EXCLUSIVE", "SHARED", &q.exclusive);
        } else if (name == "ownershipStrength") {
          const XMLElement* value = Only(file, p, "value");
          const double strength = ParseNumber(file, value);
          if (strength > 1e6 || strength != static_cast<int>(strength)) {
            Fail(file, value, "ownership strength must be an integer in [0, 1000000]");
          }
          q.ownership_strength = static_cast<int>(strength);
        } else if (name == "data_sharing") {
          // A Fast DDS transport choice; nothing to apply on other backends.
        } else {
          Fail(file, p,
               "QoS policy <" + std::string(name) + "> is not supported by palm's profiles");
        }
      }
    } else {
      Fail(file, part, "unsupported profile element <" + std::string(part_name) + ">");
    }
  }
  return q;
}

}  // namespace

QosProfiles QosProfiles::Load(const std::string& file) {
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(file.c_str()) != tinyxml2::XML_SUCCESS) {
    throw std::runtime_error("cannot read QoS profiles '" + file + "': " + doc.ErrorStr());
  }
  const XMLElement* root = doc.RootElement();
  const XMLElement* profiles = root ? root->FirstChildElement("profiles") : nullptr;
  if (profiles == nullptr) Fail(file, root, "no <dds><profiles> element");
  QosProfiles result;
  result.file_ = file;
  for (const XMLElement* e = profiles->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string_view kind = e->Name();
    if (kind != "data_writer" && kind != "data_reader") continue;
    const char* name = e->Attribute("profile_name");
    if (name == nullptr) Fail(file, e, "<" + std::string(kind) + "> without profile_name");
    auto& map = kind == "data_writer" ? result.writers_ : result.readers_;
    if (!map.emplace(name, ParseEndpoint(file, e)).second) {
      Fail(file, e, "duplicate " + std::string(kind) + " profile '" + name + "'");
    }
  }
  return result;
}

const EndpointQos& QosProfiles::Writer(const std::string& name) const {
  auto it = writers_.find(name);
  if (it == writers_.end()) {
    throw std::invalid_argument("no data_writer profile '" + name + "' in " + file_);
  }
  return it->second;
}

const EndpointQos& QosProfiles::Reader(const std::string& name) const {
  auto it = readers_.find(name);
  if (it == readers_.end()) {
    throw std::invalid_argument("no data_reader profile '" + name + "' in " + file_);
  }
  return it->second;
}

}  // namespace palm::transport::detail
