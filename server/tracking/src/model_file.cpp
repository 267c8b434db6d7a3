#include "roomcast/tracking/model_file.hpp"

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
  const std::string text = modelsToYaml(models);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw ModelFileError(path + ": cannot write target-model file");
  out << text;
  if (!out.flush()) throw ModelFileError(path + ": write failed");
}

}  // namespace roomcast::tracking
