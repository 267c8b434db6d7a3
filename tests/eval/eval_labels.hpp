#pragma once
// Hand labels of a real recording's target head, as `roomcast-eval room --labels` reads them
// (JSON, tests/eval/README.md "Label files"):
//   {"clip": "pose2sim_demo_singleperson", "target": "man in the cyan cap", "fps": 60,
//    "cameras": {"cam01": {"width": 1080, "height": 1920,
//      "frames": [{"frame": 0, "visible": true, "x": 512.0, "y": 400.5, "hx": 30.0, "hy": 38.0},
//                 {"frame": 1, "visible": false}, ...]}, ...}}
// `frame` is the video's frame index from 0; x, y the head centre and hx, hy the half axes of
// the head ellipse in that video's pixels; "visible": false (no x/y) when the head is not in
// the image. Only labelled frames are scored. A frame's optional "others" (other people's
// heads) is ignored. A mistake throws ConfigError naming the file and the key's path.
#include <map>
#include <string>

namespace roomcast::eval {

struct HeadLabel {
  bool visible = false;
  double x = 0, y = 0, hx = 0, hy = 0;
};

struct CameraLabels {
  int width = 0, height = 0;
  std::map<long, HeadLabel> frames;  // by video frame index
};

struct Labels {
  std::string file, clip, target;
  double fps = 0;  // 0 when the file does not say
  std::map<std::string, CameraLabels> cameras;
};

Labels loadLabels(const std::string& path);

}  // namespace roomcast::eval
