// The tracker parameter table (common/include/roomcast/common/tracker_param_table.hpp),
// walked whole: every key against the proto's TrackerParams (numbers, names, types), through
// the room file, the wire (both ways), `--param`, the rejection of out-of-range values (room
// file, --param, Tracker::validate) and into docs/tracker-parameters.md and the example room
// file's comments. A key added to the table is tested here without touching this file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "roomcast/common/room_config.hpp"
#include "roomcast/common/tracker_params.hpp"
#include "roomcast/tracking/model_io.hpp"

using namespace roomcast;
using google::protobuf::FieldDescriptor;
using tracking::Tracker;

namespace {

// A member added to Tracker::Params outside the table (so unreachable from the room file)
// changes its size.
struct TableParams {
#define ROOMCAST_TEST_MEMBER(name, type, def, ...) type name = def;
  ROOMCAST_TRACKER_MEMBER_PARAMS(ROOMCAST_TEST_MEMBER)
#undef ROOMCAST_TEST_MEMBER
  tracking::HistogramLayout layout;
};
static_assert(sizeof(TableParams) == sizeof(Tracker::Params),
              "every member of Tracker::Params must be a row of tracker_param_table.hpp");

std::string roomWith(const std::string& key, const std::string& value) {
  return "cameras:\n  - id: a\ntracker:\n  " + key + ": " + value + "\n";  // the key on line 4
}

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// `section` with the row's member set to `value` (no checks: for out-of-range values too).
template <class V>
TrackerSection with(TrackerSection section, std::string_view name, V value) {
  forEachTrackerParam(section, [&](const TrackerParamInfo& info, auto& v) {
    using T = std::decay_t<decltype(v)>;
    if (info.name != name) return;
    // The value's type is decided first: with a text value the numeric casts below must not
    // even be formed (clang checks them in the generic lambda's body).
    if constexpr (std::is_same_v<V, std::string>) {
      if constexpr (std::is_same_v<T, V>) v = value;
    } else if constexpr (std::is_same_v<T, std::string>) {
      return;  // a number for a text member: not this row's type
    } else if constexpr (std::is_floating_point_v<T>) {
      v = static_cast<T>(value);
    } else {  // through a signed integer: -1 wraps in an unsigned member, as over the wire
      v = static_cast<T>(static_cast<long long>(value));
    }
  });
  return section;
}

// A value in range, not the default, that a float carries exactly (the wire's first fields
// are float): a multiple of 1/64 between the bounds.
TrackerSection changed(const TrackerParamInfo& info) {
  const TrackerSection defaults;
  switch (info.kind) {
    case ParamKind::Bool:
      return with(defaults, info.name, formatTrackerParam(defaults, info.name) == "false");
    case ParamKind::Text:
      return with(defaults, info.name,
                  std::string(formatTrackerParam(defaults, info.name) == info.range.choices[0]
                                  ? info.range.choices[1]
                                  : info.range.choices[0]));
    default:
      break;
  }
  const double lo = info.range.min, hi = info.range.max, mid = lo / 2 + hi / 2;
  const double step = info.kind == ParamKind::Int ? 1.0 : 1.0 / 64;
  for (double v : {mid, (lo + mid) / 2, (mid + hi) / 2}) {
    v = std::floor(v / step) * step;
    const TrackerSection s = with(defaults, info.name, v);
    if (info.range.accepts(v) &&
        formatTrackerParam(s, info.name) != formatTrackerParam(defaults, info.name))
      return s;
  }
  ADD_FAILURE() << info.name << ": no test value";
  return defaults;
}

// Values the row must reject, as the room file and --param write them.
std::vector<std::string> outOfRange(const TrackerParamInfo& info) {
  switch (info.kind) {
    case ParamKind::Bool:
      return {"maybe"};
    case ParamKind::Text:
      return {"no-such-value"};
    default:
      break;
  }
  const double below = info.range.zero_off ? info.range.min / 2 : info.range.min - 1;
  std::vector<std::string> out;
  for (double v : {below, info.range.max + 1}) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    out.push_back(os.str());
  }
  return out;
}

std::string where(const TrackerParamInfo& info) {
  return "room.yaml:4: tracker." + std::string(info.name) + ": ";
}

}  // namespace

TEST(TrackerParamTable, MatchesTheProtoDescriptor) {
  const auto* d = v1::TrackerParams::descriptor();
  std::set<int> numbers;
  std::set<std::string_view> names;
  for (const auto& info : kTrackerParams) {
    SCOPED_TRACE(std::string(info.name));
    EXPECT_TRUE(numbers.insert(info.field).second) << "field number used twice";
    EXPECT_TRUE(names.insert(info.name).second) << "key used twice";
    const FieldDescriptor* f = d->FindFieldByNumber(info.field);
    ASSERT_NE(f, nullptr) << "TrackerParams has no field " << info.field;
    EXPECT_EQ(f->name(), info.name);
    EXPECT_FALSE(f->is_repeated());
    switch (info.kind) {
      case ParamKind::Int:
        EXPECT_TRUE(f->cpp_type() == FieldDescriptor::CPPTYPE_UINT32 ||
                    f->cpp_type() == FieldDescriptor::CPPTYPE_UINT64)
            << f->type_name();
        EXPECT_GE(info.range.min, 0) << "an unsigned wire field";
        if (f->cpp_type() == FieldDescriptor::CPPTYPE_UINT32) {
          EXPECT_LE(info.range.max, 4294967295.0);
        }
        break;
      case ParamKind::Real:
        EXPECT_TRUE(f->cpp_type() == FieldDescriptor::CPPTYPE_FLOAT ||
                    f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE)
            << f->type_name();
        break;
      case ParamKind::Bool:
        EXPECT_EQ(f->cpp_type(), FieldDescriptor::CPPTYPE_BOOL);
        break;
      case ParamKind::Text:
        EXPECT_EQ(f->cpp_type(), FieldDescriptor::CPPTYPE_STRING);
        break;
    }
    // Fields 1-19 are from before `optional`; a newer one without presence would arrive as 0
    // from an editor that does not know it.
    if (info.field > 19) {
      EXPECT_TRUE(f->has_presence());
    }
  }
  EXPECT_EQ(static_cast<std::size_t>(d->field_count()), std::size(kTrackerParams))
      << "a TrackerParams field that is not in the table";
}

TEST(TrackerParamTable, DefaultsAreInRangeAndAgreeWithTrackerParams) {
  const TrackerSection defaults;
  EXPECT_EQ(checkTrackerParams(defaults), "");
  const TrackerSection from_params = tracking::toSection(Tracker::Params{});
  for (const auto& info : kTrackerParams)
    EXPECT_EQ(formatTrackerParam(from_params, info.name), formatTrackerParam(defaults, info.name))
        << info.name;
  EXPECT_EQ(tracking::toParams(defaults), Tracker::Params{});
}

TEST(TrackerParamTable, EveryKeyTravelsThroughRoomFileWireAndParam) {
  for (const auto& info : kTrackerParams) {
    SCOPED_TRACE(std::string(info.name));
    const TrackerSection expected = changed(info);
    const std::string text = formatTrackerParam(expected, info.name);
    auto value = [&](const TrackerSection& s) { return formatTrackerParam(s, info.name); };

    // Room file -> TrackerSection -> Tracker::Params, directly and through the wire.
    const TrackerSection room =
        parseRoomConfig(roomWith(std::string(info.name), text), "room.yaml").tracker;
    EXPECT_EQ(value(room), text);
    EXPECT_EQ(value(tracking::toSection(tracking::toParams(room))), text);
    EXPECT_EQ(value(tracking::toSection(tracking::paramsFromSection(room))), text);

    // The wire, both ways, from the section and from Params; every key is on it.
    const v1::TrackerParams wire = trackerParams(expected);
    EXPECT_TRUE(wire.GetReflection()->HasField(
        wire, v1::TrackerParams::descriptor()->FindFieldByNumber(info.field)));
    EXPECT_EQ(value(trackerSection(wire)), text);
    const Tracker::Params params = tracking::toParams(expected);
    EXPECT_EQ(value(tracking::toSection(tracking::paramsFromProto(tracking::toProto(params)))),
              text);
    // A key left out by an older editor keeps the default (or is 0, fields 1-19 where 0 is valid).
    v1::TrackerParams missing = wire;
    missing.GetReflection()->ClearField(
        &missing, v1::TrackerParams::descriptor()->FindFieldByNumber(info.field));
    const std::string zero = value(with(TrackerSection{}, info.name, 0.0));
    const std::string kept = value(trackerSection(missing));
    EXPECT_TRUE(kept == value(TrackerSection{}) || (info.field <= 19 && kept == zero)) << kept;

    // --param.
    Tracker::Params overridden;
    std::string error;
    EXPECT_TRUE(tracking::setParam(overridden, std::string(info.name) + "=" + text, error))
        << error;
    EXPECT_EQ(value(tracking::toSection(overridden)), text);
  }
  Tracker::Params p;
  std::string error;
  EXPECT_FALSE(tracking::setParam(p, "no_such_key=1", error));
  EXPECT_NE(error.find("unknown tracker parameter 'no_such_key'"), std::string::npos) << error;
  EXPECT_FALSE(tracking::setParam(p, "num_particles", error));
}

TEST(TrackerParamTable, EveryKeyRejectsValuesOutOfRange) {
  for (const auto& info : kTrackerParams) {
    for (const std::string& bad : outOfRange(info)) {
      SCOPED_TRACE(std::string(info.name) + " = " + bad);
      const std::string key(info.name);
      try {
        parseRoomConfig(roomWith(key, bad), "room.yaml");
        ADD_FAILURE() << "the room file accepted it";
      } catch (const ConfigError& e) {
        EXPECT_EQ(std::string(e.what()).rfind(where(info), 0), 0u) << e.what();
        if (info.kind == ParamKind::Int || info.kind == ParamKind::Real) {
          EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
        }
      }
      Tracker::Params p;
      std::string error;
      EXPECT_FALSE(tracking::setParam(p, key + "=" + bad, error));
      EXPECT_EQ(error.rfind(key + ": ", 0), 0u) << error;
      EXPECT_EQ(p, Tracker::Params{}) << "a rejected override changed the parameters";
      // The tracker (and so a worker given it over the wire) rejects it too: colour spaces
      // and booleans cannot hold a bad value once they are Params.
      if (info.kind == ParamKind::Int || info.kind == ParamKind::Real) {
        const TrackerSection raw = with(TrackerSection{}, info.name, std::stod(bad));
        EXPECT_EQ(checkTrackerParams(raw).rfind(key + ": ", 0), 0u) << checkTrackerParams(raw);
        const std::string why = Tracker::validate(tracking::toParams(raw), {});
        EXPECT_EQ(why.rfind(key + ": ", 0), 0u) << why;
      }
    }
  }
}

TEST(TrackerParamTable, DocsFileIsUpToDate) {
  const std::string committed = readFile(ROOMCAST_SOURCE_DIR "/docs/tracker-parameters.md");
  EXPECT_EQ(committed, trackerParamsMarkdown())
      << "regenerate it: roomcast-eval params --markdown > docs/tracker-parameters.md";
  for (const auto& info : kTrackerParams)
    EXPECT_NE(committed.find("| `" + std::string(info.name) + "` |"), std::string::npos)
        << info.name;
}

// Every key line of a room file's tracker: section in config/ carries the table's comment, and
// the example room lists every key (roomcast-eval params --yaml --config writes the section).
TEST(TrackerParamTable, RoomFileCommentsComeFromTheTable) {
  for (const auto& entry : std::filesystem::directory_iterator(ROOMCAST_SOURCE_DIR "/config")) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    std::istringstream in(readFile(entry.path()));
    std::set<std::string> keys;
    bool in_tracker = false;
    for (std::string line; std::getline(in, line);) {
      if (!line.empty() && line[0] != ' ' && line[0] != '#') in_tracker = line == "tracker:";
      if (!in_tracker || line.rfind("  ", 0) != 0 || line[2] == ' ' || line[2] == '#') continue;
      const std::string key = line.substr(2, line.find(':') - 2);
      const auto hash = line.find("# ");
      if (key == "models") continue;
      const TrackerParamInfo* info = findTrackerParam(key);
      ASSERT_NE(info, nullptr) << line;
      keys.insert(key);
      ASSERT_NE(hash, std::string::npos) << line;
      EXPECT_EQ(line.substr(hash + 2), trackerParamComment(*info)) << line;
    }
    if (entry.path().filename() == "classroom.yaml") {
      EXPECT_EQ(keys.size(), std::size(kTrackerParams)) << "the example room lists every key";
      const RoomConfig room = loadRoomConfig(entry.path().string());
      const std::string section = readFile(entry.path());
      EXPECT_NE(section.find(trackerSectionYaml(room.tracker)), std::string::npos)
          << "regenerate it: roomcast-eval params --yaml --config config/classroom.yaml";
    }
  }
}
