#pragma once
// The tracker parameter table (tracker_param_table.hpp) at run time, and what common drives
// from it: the room file's `tracker:` section (TrackerSection, read in room_config.cpp), its
// wire form (TrackerParams, converted by reflection over the table's field numbers), range
// checks, NAME=VALUE overrides (`--param`), and the generated reference (markdown) and
// commented room-file section. tracking/model_io.hpp turns a TrackerSection into
// Tracker::Params and back. Stateless functions; safe from any thread.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "roomcast/common/room_config.hpp"
#include "roomcast/proto/roomcast.pb.h"

namespace roomcast {

// What values a parameter accepts.
struct ParamRange {
  double min = 0, max = 0;
  bool zero_off = false;                      // 0 is accepted too (0 = off)
  std::array<std::string_view, 2> choices{};  // a text parameter's values

  bool accepts(double v) const { return (v >= min && v <= max) || (zero_off && v == 0); }
  bool accepts(std::string_view v) const { return v == choices[0] || v == choices[1]; }
};

// The table's range column.
namespace param_range {
constexpr ParamRange between(double lo, double hi) {
  return {lo, hi};
}
constexpr ParamRange zeroOr(double lo, double hi) {
  return {lo, hi, true};
}
constexpr ParamRange oneOf(std::string_view a, std::string_view b) {
  return {0, 0, false, {a, b}};
}
constexpr ParamRange yesNo() {
  return {0, 1};
}
}  // namespace param_range

enum class ParamKind { Int, Real, Bool, Text };

template <class T>
constexpr ParamKind paramKind() {
  if constexpr (std::is_same_v<T, bool>) return ParamKind::Bool;
  if constexpr (std::is_same_v<T, double>) return ParamKind::Real;
  if constexpr (std::is_same_v<T, std::string>) return ParamKind::Text;
  return ParamKind::Int;
}

// One row of the table; the default is TrackerSection{}'s member.
struct TrackerParamInfo {
  std::string_view name;
  ParamKind kind;
  ParamRange range;
  std::string_view unit;
  int field;  // TrackerParams field number (never changes)
  std::string_view doc;
};

#define ROOMCAST_TRACKER_PARAM_INFO(name, type, def, range, unit, field, doc) \
  TrackerParamInfo{#name, paramKind<type>(), param_range::range, unit, field, doc},
inline constexpr TrackerParamInfo kTrackerParams[] = {
    ROOMCAST_TRACKER_PARAMS(ROOMCAST_TRACKER_PARAM_INFO)};
#undef ROOMCAST_TRACKER_PARAM_INFO

// Calls fn(const TrackerParamInfo&, member) for every row, in table order; the member is
// TrackerSection's (int, double, bool, std::uint64_t or std::string, const if s is).
template <class Section, class Fn>
void forEachTrackerParam(Section& s, Fn&& fn) {
  const TrackerParamInfo* info = kTrackerParams;
#define ROOMCAST_TRACKER_PARAM_VISIT(name, ...) fn(*info++, s.name);
  ROOMCAST_TRACKER_PARAMS(ROOMCAST_TRACKER_PARAM_VISIT)
#undef ROOMCAST_TRACKER_PARAM_VISIT
}

const TrackerParamInfo* findTrackerParam(std::string_view name);  // nullptr: no such key

// Reads every key of the table from the room file's tracker: section into `section` (absent
// keys keep its value); a wrong type or a value out of range throws ConfigError naming the
// file, line and key. Leaves the section's other keys (models) and finish() to the caller.
void readTrackerParams(const YamlSection& yaml, TrackerSection& section);

// "" when every value is in its range, else "<key>: value 0 out of range [10, 100000]".
std::string checkTrackerParams(const TrackerSection& section);

// Applies one NAME=VALUE override (the eval's --param), parsed and checked as the room file's
// key would be. False, with a reason naming the key, for an unknown key or a bad value.
bool setTrackerParam(TrackerSection& section, std::string_view assignment, std::string& error);

// The value as the room file writes it: shortest round-trip decimal, true/false, text.
std::string formatTrackerParam(const TrackerSection& section, std::string_view name);
std::string describeRange(const TrackerParamInfo& info);  // "[10, 100000]", "0 or [1, 100]"
// The room file's comment on the key's line: the doc, then range and unit.
std::string trackerParamComment(const TrackerParamInfo& info);

// Every key of the section (the wire field of every table row). Float fields round.
v1::TrackerParams trackerParams(const TrackerSection& section);
// The section a worker gets: a field with presence (optional) keeps the default when absent;
// one without (the first 19) does when it is 0 or "" and its range excludes that (an empty
// colour space, 0 particles), else it is taken as it is.
TrackerSection trackerSection(const v1::TrackerParams& proto);

// docs/tracker-parameters.md: a markdown table of every row with its default.
std::string trackerParamsMarkdown();
// A commented `tracker:` section of the room file with the section's values.
std::string trackerSectionYaml(const TrackerSection& section);

}  // namespace roomcast
