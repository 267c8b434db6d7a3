#pragma once
// Target models: one normalised colour histogram per view of the person ("front", "side",
// "back", ...), as in seeds/color-tracking-multi-camera.txt §3. A model remembers the half
// axes of the ellipse it was enrolled from, which gives the tracker a size to search with.
// Pure data and computation; the file format lives in model_io.hpp.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/tracking/color_histogram.hpp"

namespace roomcast::tracking {

struct TargetModel {
  std::string view;  // "front", "side", "back", ...
  HistogramLayout layout;
  std::vector<float> histogram;  // layout.size() values, sum 1
  double hx_px = 0, hy_px = 0;   // ellipse the model was enrolled from; 0 = unknown
  // Grey template of the enrolled box (greyTemplate()): kTemplateCells^2 values, zero mean,
  // unit norm; empty = none (an older model file, or a flat patch). The tracker's template
  // cue uses it for this view instead of one taken at run time.
  std::vector<float> grey_template;
};

// The template cue's grid: the box 2 hx x 2 hy around an ellipse on kTemplateCells^2 cells
// (why 12 cells and that box: docs/notes/headers.md).
inline constexpr int kTemplateCells = 12;
inline constexpr int kTemplateSize = kTemplateCells * kTemplateCells;

// The grey patch of the box 2 hx x 2 hy around `e` in the 8-bit grey image `grey`, each cell
// the sum of four reads (at 1/4 and 3/4 of the cell: a little low-pass against aliasing on
// large boxes), zero-mean and unit-norm, into out[kTemplateSize]. Reads outside the image
// are clamped to its border. False (out undefined) for a malformed ellipse, an empty image
// or a flat patch (standard deviation below one grey level).
bool greyTemplate(const cv::Mat& grey, const Ellipse& e, float* out);

// Makes t[0..n) zero-mean and unit-norm in place (what greyTemplate() yields, after a blend
// or a sum of templates). False when the sum of squares about the mean is below min_sum_sq
// (a flat patch): t is then zero-mean but not scaled.
bool normalizeTemplate(float* t, int n, float min_sum_sq);

// The histogram of `ellipse` in `bgr` as a model of `view`, with its grey template (empty
// when the patch is flat). Returns false (and leaves
// `out` alone) when the ellipse is malformed, outside the frame or the frame is not BGR.
bool makeTargetModel(const std::string& view, const cv::Mat& bgr, const Ellipse& ellipse,
                     const HistogramLayout& layout, TargetModel& out);

// Averages several models of the same view (e.g. enrolled from several frames) into one.
// All must share `layout`; the half axes are averaged too.
TargetModel averageModels(const std::vector<TargetModel>& models);

// "" when `model` fits a tracker using `layout`, else a sentence saying what is wrong,
// e.g. "target model 'side' has 16x16x16 hsv bins, the tracker uses 8x8x8 bgr".
std::string checkModel(const TargetModel& model, const HistogramLayout& layout);
// The same for a model set: also rejects an empty set and duplicate views.
std::string checkModels(const std::vector<TargetModel>& models, const HistogramLayout& layout);

}  // namespace roomcast::tracking
