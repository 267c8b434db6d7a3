#include "roomcast/tracking/model_io.hpp"

#include <algorithm>

#include "roomcast/common/tracker_params.hpp"

#include <opencv2/core.hpp>

namespace roomcast::tracking {

namespace {
constexpr const char* kFormat = "roomcast-target-models";
}

std::string modelsToYaml(const std::vector<TargetModel>& models) {
  cv::FileStorage fs(
      ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "format" << kFormat;
  fs << "version" << 1;
  fs << "models"
     << "[";
  for (const auto& m : models) {
    fs << "{";
    fs << "view" << m.view;
    fs << "color_space" << toString(m.layout.color_space);
    fs << "bins"
       << "[" << m.layout.bins_c0 << m.layout.bins_c1 << m.layout.bins_c2 << "]";
    fs << "hx_px" << m.hx_px;
    fs << "hy_px" << m.hy_px;
    cv::Mat hist(1, static_cast<int>(m.histogram.size()), CV_32F,
                 const_cast<float*>(m.histogram.data()));
    fs << "histogram" << hist;
    if (!m.grey_template.empty()) {
      cv::Mat t(1, static_cast<int>(m.grey_template.size()), CV_32F,
                const_cast<float*>(m.grey_template.data()));
      fs << "grey_template" << t;
    }
    fs << "}";
  }
  fs << "]";
  return fs.releaseAndGetString();
}

std::vector<TargetModel> modelsFromYaml(const std::string& text, const std::string& origin) {
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    throw ModelFileError(origin + ": not a valid OpenCV FileStorage YAML: " + e.err);
  }
  if (!fs.isOpened()) throw ModelFileError(origin + ": not a valid OpenCV FileStorage YAML");
  auto fail = [&](const std::string& where, const std::string& what) {
    throw ModelFileError(origin + ": " + where + ": " + what);
  };
  if (fs["format"].empty() || static_cast<std::string>(fs["format"]) != kFormat)
    fail("format", std::string("expected '") + kFormat + "' (a file written by roomcast-enroll)");
  if (static_cast<int>(fs["version"]) != 1) fail("version", "only version 1 is supported");
  const cv::FileNode list = fs["models"];
  if (!list.isSeq() || list.size() == 0) fail("models", "expected a non-empty list");
  std::vector<TargetModel> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const cv::FileNode node = list[static_cast<int>(i)];
    const std::string where = "models[" + std::to_string(i) + "]";
    if (!node.isMap()) fail(where, "expected a map");
    TargetModel m;
    if (!node["view"].isString()) fail(where + ".view", "missing (front, side, back, ...)");
    m.view = static_cast<std::string>(node["view"]);
    const std::string cs =
        node["color_space"].isString() ? static_cast<std::string>(node["color_space"]) : "";
    if (!parseColorSpace(cs, m.layout.color_space))
      fail(where + ".color_space", "expected bgr or hsv, got '" + cs + "'");
    const cv::FileNode bins = node["bins"];
    if (!bins.isSeq() || bins.size() != 3) fail(where + ".bins", "expected three bin counts");
    m.layout.bins_c0 = static_cast<int>(bins[0]);
    m.layout.bins_c1 = static_cast<int>(bins[1]);
    m.layout.bins_c2 = static_cast<int>(bins[2]);
    if (!m.layout.valid()) fail(where + ".bins", "bin counts must be in [1, 64]");
    m.hx_px = node["hx_px"].empty() ? 0.0 : static_cast<double>(node["hx_px"]);
    m.hy_px = node["hy_px"].empty() ? 0.0 : static_cast<double>(node["hy_px"]);
    cv::Mat hist;
    try {
      node["histogram"] >> hist;
    } catch (const cv::Exception& e) {
      fail(where + ".histogram", e.err);
    }
    if (hist.empty()) fail(where + ".histogram", "missing");
    hist.convertTo(hist, CV_32F);
    hist = hist.reshape(1, 1);
    m.histogram.assign(hist.ptr<float>(0), hist.ptr<float>(0) + hist.cols);
    if (!node["grey_template"].empty()) {  // optional: files from before it existed lack it
      cv::Mat t;
      try {
        node["grey_template"] >> t;
      } catch (const cv::Exception& e) {
        fail(where + ".grey_template", e.err);
      }
      if (!t.empty()) {
        t.convertTo(t, CV_32F);
        t = t.reshape(1, 1);
        m.grey_template.assign(t.ptr<float>(0), t.ptr<float>(0) + t.cols);
      }
    }
    if (std::string err = checkModel(m, m.layout); !err.empty()) fail(where, err);
    out.push_back(std::move(m));
  }
  return out;
}

TrackerSection toSection(const Tracker::Params& p) {
  TrackerSection s;
#define ROOMCAST_TRACKER_PARAMS_COPY(name, ...) s.name = p.name;
  ROOMCAST_TRACKER_MEMBER_PARAMS(ROOMCAST_TRACKER_PARAMS_COPY)
#undef ROOMCAST_TRACKER_PARAMS_COPY
  // The room file and the wire carry one bin count for all channels.
  s.bins_per_channel = p.layout.bins_c0;
  s.color_space = toString(p.layout.color_space);
  return s;
}

Tracker::Params toParams(const TrackerSection& s) {
  Tracker::Params p;
#define ROOMCAST_TRACKER_PARAMS_COPY(name, ...) p.name = s.name;
  ROOMCAST_TRACKER_MEMBER_PARAMS(ROOMCAST_TRACKER_PARAMS_COPY)
#undef ROOMCAST_TRACKER_PARAMS_COPY
  p.layout.bins_c0 = p.layout.bins_c1 = p.layout.bins_c2 = s.bins_per_channel;
  parseColorSpace(s.color_space, p.layout.color_space);  // checked where the section was read
  return p;
}

// Through the wire's form, so that the values are those an editor would send.
Tracker::Params paramsFromSection(const TrackerSection& s) {
  return paramsFromProto(trackerParams(s));
}

Tracker::Params paramsFromProto(const v1::TrackerParams& t) {
  return toParams(trackerSection(t));
}

v1::TrackerParams toProto(const Tracker::Params& p) {
  return trackerParams(toSection(p));
}

std::string checkParams(const Tracker::Params& p) {
  if (std::string err = checkTrackerParams(toSection(p)); !err.empty()) return err;
  // The table checks bins_c0 (as bins_per_channel); the other two channels here.
  if (!p.layout.valid()) return "histogram layout " + p.layout.describe() + " is invalid";
  return "";
}

bool setParam(Tracker::Params& p, std::string_view assignment, std::string& error) {
  TrackerSection s = toSection(p);
  if (!setTrackerParam(s, assignment, error)) return false;
  p = toParams(s);
  return true;
}

v1::TargetModel toProto(const TargetModel& m) {
  v1::TargetModel t;
  t.set_view(m.view);
  t.set_bins_c0(static_cast<std::uint32_t>(m.layout.bins_c0));
  t.set_bins_c1(static_cast<std::uint32_t>(m.layout.bins_c1));
  t.set_bins_c2(static_cast<std::uint32_t>(m.layout.bins_c2));
  t.set_color_space(toString(m.layout.color_space));
  t.mutable_histogram()->Assign(m.histogram.begin(), m.histogram.end());
  t.set_hx_px(static_cast<float>(m.hx_px));
  t.set_hy_px(static_cast<float>(m.hy_px));
  t.mutable_grey_template()->Assign(m.grey_template.begin(), m.grey_template.end());
  return t;
}

bool fromProto(const v1::TargetModel& t, TargetModel& out, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = "target model '" + t.view() + "': " + why;
    return false;
  };
  TargetModel m;
  m.view = t.view();
  if (!parseColorSpace(t.color_space(), m.layout.color_space))
    return fail("unknown color_space '" + t.color_space() + "'");
  m.layout.bins_c0 = static_cast<int>(t.bins_c0());
  m.layout.bins_c1 = static_cast<int>(t.bins_c1());
  m.layout.bins_c2 = static_cast<int>(t.bins_c2());
  if (!m.layout.valid()) return fail("bin counts must be in [1, 64]");
  if (t.histogram_size() != m.layout.size())
    return fail(std::to_string(t.histogram_size()) + " histogram values, " + m.layout.describe() +
                " needs " + std::to_string(m.layout.size()));
  m.histogram.assign(t.histogram().begin(), t.histogram().end());
  m.hx_px = t.hx_px();
  m.hy_px = t.hy_px();
  m.grey_template.assign(t.grey_template().begin(), t.grey_template().end());
  // The checks a model file gets (half axes, template size, finite values).
  if (std::string err = checkModel(m, m.layout); !err.empty()) {
    if (error) *error = err;
    return false;
  }
  out = std::move(m);
  return true;
}

v1::TrackStatus toProto(TrackStatus status) {
  switch (status) {
    case TrackStatus::Searching:
      return v1::TRACK_STATUS_SEARCHING;
    case TrackStatus::Tracking:
      return v1::TRACK_STATUS_TRACKING;
    case TrackStatus::Lost:
      return v1::TRACK_STATUS_LOST;
  }
  return v1::TRACK_STATUS_UNSPECIFIED;
}

void fillReport(const TrackResult& r, v1::TrackReport& report) {
  report.set_status(toProto(r.status));
  v1::EllipseState* e = report.mutable_estimate();
  e->set_x_px(static_cast<float>(r.estimate.x));
  e->set_y_px(static_cast<float>(r.estimate.y));
  e->set_vx_px(static_cast<float>(r.estimate.vx));
  e->set_vy_px(static_cast<float>(r.estimate.vy));
  e->set_hx_px(static_cast<float>(r.estimate.hx));
  e->set_hy_px(static_cast<float>(r.estimate.hy));
  e->set_scale_rate(static_cast<float>(r.estimate.scale_rate));
  report.clear_hypotheses();
  for (const auto& h : r.hypotheses) {
    v1::Hypothesis* p = report.add_hypotheses();
    p->set_x_px(static_cast<float>(h.x));
    p->set_y_px(static_cast<float>(h.y));
    p->set_hx_px(static_cast<float>(h.hx));
    p->set_hy_px(static_cast<float>(h.hy));
    p->set_weight(static_cast<float>(h.weight));
    p->set_rho(static_cast<float>(h.rho));
  }
  report.clear_scores();
  for (const auto& s : r.scores) {
    v1::ModelScore* p = report.add_scores();
    p->set_view(s.view);
    p->set_rho(static_cast<float>(s.rho));
    p->set_rho_smoothed(static_cast<float>(s.rho_smoothed));
  }
  report.set_best_view(r.best_view);
  report.set_appearance_threshold(static_cast<float>(r.threshold));
  report.set_found_fraction(static_cast<float>(r.found_fraction));
  report.set_processing_ms(static_cast<float>(r.update_ms));
  report.set_hint_applied(r.hint_applied);
  // Far (a degenerate estimate is infinitely far) is sent as 1 km: the wire carries finite values.
  report.set_geometry_distance_m(static_cast<float>(std::min(r.geometry_distance_m, 1000.0)));
  report.set_person_evidence(static_cast<float>(r.person_evidence));
  report.set_evidence_age_s(static_cast<float>(r.evidence_age_s));
}

}  // namespace roomcast::tracking
