// Where the shipped models are when $KR210_TWIN_MODELS does not say: compiled
// twice (models/CMakeLists.txt), with the source folder for the build tree and
// with the install folder for the installed package.
#pragma once

namespace twin::models::detail {
const char* builtin_models_dir();
}  // namespace twin::models::detail
