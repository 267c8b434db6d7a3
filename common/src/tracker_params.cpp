#include "roomcast/common/tracker_params.hpp"

#include <charconv>
#include <climits>
#include <cstdint>
#include <memory>
#include <sstream>
#include <type_traits>

namespace roomcast {

namespace {

using google::protobuf::FieldDescriptor;

template <class T>
std::string formatValue(const T& v) {
  if constexpr (std::is_same_v<T, std::string>) {
    return v;
  } else if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_same_v<T, double>) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round trip
    return std::string(buf, r.ptr);
  } else {
    return std::to_string(v);
  }
}

std::string formatBound(const TrackerParamInfo& info, double bound) {
  return info.kind == ParamKind::Int ? std::to_string(static_cast<long>(bound))
                                     : formatValue(bound);
}

// "" when the value is in the row's range, else why not (the room file's wording).
template <class T>
std::string checkValue(const TrackerParamInfo& info, const T& v) {
  if constexpr (std::is_same_v<T, std::string>) {
    if (info.range.accepts(std::string_view(v))) return "";
    return "'" + v + "' is not one of: " + describeRange(info);
  } else {
    if (info.range.accepts(static_cast<double>(v))) return "";
    return "value " + formatValue(v) + " out of range " + describeRange(info);
  }
}

template <class T>
void setField(v1::TrackerParams& p, const FieldDescriptor* f, const T& v) {
  const auto* r = p.GetReflection();
  if constexpr (std::is_same_v<T, std::string>) {
    r->SetString(&p, f, v);
  } else {
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_BOOL:
        r->SetBool(&p, f, static_cast<bool>(v));
        break;
      case FieldDescriptor::CPPTYPE_FLOAT:
        r->SetFloat(&p, f, static_cast<float>(v));
        break;
      case FieldDescriptor::CPPTYPE_DOUBLE:
        r->SetDouble(&p, f, static_cast<double>(v));
        break;
      case FieldDescriptor::CPPTYPE_UINT32:
        r->SetUInt32(&p, f, static_cast<std::uint32_t>(v));
        break;
      case FieldDescriptor::CPPTYPE_UINT64:
        r->SetUInt64(&p, f, static_cast<std::uint64_t>(v));
        break;
      case FieldDescriptor::CPPTYPE_INT32:
        r->SetInt32(&p, f, static_cast<std::int32_t>(v));
        break;
      case FieldDescriptor::CPPTYPE_INT64:
        r->SetInt64(&p, f, static_cast<std::int64_t>(v));
        break;
      default:  // a number in a string or message field: the table test rejects that
        break;
    }
  }
}

template <class T>
void getField(const v1::TrackerParams& p, const FieldDescriptor* f, T& v) {
  const auto* r = p.GetReflection();
  if constexpr (std::is_same_v<T, std::string>) {
    v = r->GetString(p, f);
  } else {
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_BOOL:
        v = static_cast<T>(r->GetBool(p, f));
        break;
      case FieldDescriptor::CPPTYPE_FLOAT:
        v = static_cast<T>(r->GetFloat(p, f));
        break;
      case FieldDescriptor::CPPTYPE_DOUBLE:
        v = static_cast<T>(r->GetDouble(p, f));
        break;
      case FieldDescriptor::CPPTYPE_UINT32:
        v = static_cast<T>(r->GetUInt32(p, f));
        break;
      case FieldDescriptor::CPPTYPE_UINT64:
        v = static_cast<T>(r->GetUInt64(p, f));
        break;
      case FieldDescriptor::CPPTYPE_INT32:
        v = static_cast<T>(r->GetInt32(p, f));
        break;
      case FieldDescriptor::CPPTYPE_INT64:
        v = static_cast<T>(r->GetInt64(p, f));
        break;
      default:
        break;
    }
  }
}

const FieldDescriptor* wireField(const TrackerParamInfo& info) {
  return v1::TrackerParams::descriptor()->FindFieldByNumber(info.field);
}

}  // namespace

const TrackerParamInfo* findTrackerParam(std::string_view name) {
  for (const auto& info : kTrackerParams)
    if (info.name == name) return &info;
  return nullptr;
}

void readTrackerParams(const YamlSection& yaml, TrackerSection& section) {
  forEachTrackerParam(section, [&](const TrackerParamInfo& info, auto& v) {
    using T = std::decay_t<decltype(v)>;
    const std::string key(info.name);
    std::string why;
    // Every getter marks the key as read, also when it is absent or empty ("key:").
    if constexpr (std::is_same_v<T, bool>) {
      v = yaml.getBool(key, v);
    } else if constexpr (std::is_same_v<T, std::string>) {
      v = yaml.getString(key, v);
      why = checkValue(info, v);
    } else if constexpr (std::is_same_v<T, double>) {
      v = yaml.getDouble(key, v);
      why = checkValue(info, v);
    } else {
      const long n = yaml.getInt(key, static_cast<long>(v), LONG_MIN, LONG_MAX);
      why = checkValue(info, n);
      v = static_cast<T>(n);
    }
    if (!why.empty() && yaml.has(key)) yaml.fail(key, why);
  });
}

std::string checkTrackerParams(const TrackerSection& section) {
  std::string error;
  forEachTrackerParam(section, [&](const TrackerParamInfo& info, const auto& v) {
    if (!error.empty()) return;
    if (std::string why = checkValue(info, v); !why.empty())
      error = std::string(info.name) + ": " + why;
  });
  return error;
}

bool setTrackerParam(TrackerSection& section, std::string_view assignment, std::string& error) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos) {
    error = "expected NAME=VALUE, got '" + std::string(assignment) + "'";
    return false;
  }
  const std::string name(assignment.substr(0, eq)), value(assignment.substr(eq + 1));
  if (!findTrackerParam(name)) {
    error = "unknown tracker parameter '" + name + "'";
    return false;
  }
  // The room file's reader on a one-key section: the same syntax, range and messages.
  YAML::Node map(YAML::NodeType::Map);
  map[name] = value;
  TrackerSection next = section;
  try {
    readTrackerParams(YamlSection(map, "", std::make_shared<const std::string>("")), next);
  } catch (const ConfigError& e) {
    error = name + ": " + e.problem();
    return false;
  }
  section = std::move(next);
  return true;
}

std::string formatTrackerParam(const TrackerSection& section, std::string_view name) {
  std::string out;
  forEachTrackerParam(section, [&](const TrackerParamInfo& info, const auto& v) {
    if (info.name == name) out = formatValue(v);
  });
  return out;
}

std::string describeRange(const TrackerParamInfo& info) {
  switch (info.kind) {
    case ParamKind::Text:
      return std::string(info.range.choices[0]) + ", " + std::string(info.range.choices[1]);
    case ParamKind::Bool:
      return "true, false";
    default:
      return (info.range.zero_off ? "0 or [" : "[") + formatBound(info, info.range.min) + ", " +
             formatBound(info, info.range.max) + "]";
  }
}

std::string trackerParamComment(const TrackerParamInfo& info) {
  std::string c(info.doc);
  if (info.kind == ParamKind::Bool) return c;
  c += "; " + describeRange(info);
  if (!info.unit.empty()) c += " " + std::string(info.unit);
  return c;
}

v1::TrackerParams trackerParams(const TrackerSection& section) {
  v1::TrackerParams p;
  forEachTrackerParam(section, [&](const TrackerParamInfo& info, const auto& v) {
    // Every row has its field: the table test checks the numbers against the proto.
    if (const FieldDescriptor* f = wireField(info)) setField(p, f, v);
  });
  return p;
}

TrackerSection trackerSection(const v1::TrackerParams& proto) {
  TrackerSection section;
  const auto* r = proto.GetReflection();
  forEachTrackerParam(section, [&](const TrackerParamInfo& info, auto& v) {
    using T = std::decay_t<decltype(v)>;
    const FieldDescriptor* f = wireField(info);
    if (!f) return;
    // Without presence, HasField is false exactly for 0 / "".
    const bool zero_valid = checkValue(info, T{}).empty();
    if (!r->HasField(proto, f) && (f->has_presence() || !zero_valid)) return;
    getField(proto, f, v);
  });
  return section;
}

std::string trackerParamsMarkdown() {
  const TrackerSection defaults;
  std::ostringstream md;
  md << "# Tracker parameters\n\n"
        "Generated by `roomcast-eval params --markdown` from the table in\n"
        "`common/include/roomcast/common/tracker_param_table.hpp`: do not edit (a unit test\n"
        "checks that this file is up to date). Every key goes in the room file's `tracker:`\n"
        "section, travels to the workers in `TrackerParams` (`proto/roomcast.proto`) under\n"
        "its field number, and can be overridden in `roomcast-eval track --param KEY=VALUE`.\n"
        "A value outside its range is rejected. `server/tracking/README.md` explains the\n"
        "cues beyond the seed paper; `docs/notes/tracking.md` has their measurements.\n\n"
        "| key | default | range | unit | wire field | meaning |\n"
        "|---|---|---|---|---|---|\n";
  for (const auto& info : kTrackerParams) {
    const FieldDescriptor* f = wireField(info);
    md << "| `" << info.name << "` | " << formatTrackerParam(defaults, info.name) << " | "
       << describeRange(info) << " | " << info.unit << " | " << info.field << " ("
       << (f ? f->type_name() : "missing") << ") | " << info.doc << " |\n";
  }
  return md.str();
}

std::string trackerSectionYaml(const TrackerSection& section) {
  constexpr std::size_t kCommentColumn = 37;
  std::string out =
      "tracker:\n"
      "  # Every key, its meaning and range (roomcast-eval params --yaml writes this section;\n"
      "  # docs/tracker-parameters.md explains each key).\n";
  for (const auto& info : kTrackerParams) {
    std::string line =
        "  " + std::string(info.name) + ": " + formatTrackerParam(section, info.name);
    line.resize(std::max(line.size() + 1, kCommentColumn), ' ');
    out += line + "# " + trackerParamComment(info) + "\n";
  }
  return out;
}

}  // namespace roomcast
