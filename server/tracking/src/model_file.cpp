#include "roomcast/tracking/model_file.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "roomcast/tracking/model_io.hpp"

namespace roomcast::tracking {

std::vector<TargetModel> loadModelFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelFileError(path + ": cannot open target-model file");
  std::ostringstream text;
  text << in.rdbuf();
  return modelsFromYaml(text.str(), path);
}

void saveModelFile(const std::string& path, const std::vector<TargetModel>& models) {
  // Written beside the target and renamed over it: a reader (or a crash) never sees half a
  // file, which matters when a live worker rewrites its enrolled models.
  const std::string text = modelsToYaml(models);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw ModelFileError(path + ": cannot write target-model file");
    out << text;
    if (!out.flush()) {
      std::remove(tmp.c_str());
      throw ModelFileError(path + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw ModelFileError(path + ": cannot replace the target-model file");
  }
}

}  // namespace roomcast::tracking
