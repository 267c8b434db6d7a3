#pragma once
// Reading and writing target-model files (format in model_io.hpp). The only file I/O of
// the tracking library, kept apart so the filter itself stays pure.

#include <string>
#include <vector>

#include "roomcast/tracking/target_model.hpp"

namespace roomcast::tracking {

// Throws ModelFileError naming the file.
std::vector<TargetModel> loadModelFile(const std::string& path);
void saveModelFile(const std::string& path, const std::vector<TargetModel>& models);

}  // namespace roomcast::tracking
