#include "models_location.hpp"

#ifndef TWIN_MODELS_DIR
#error "TWIN_MODELS_DIR must name the models folder"
#endif

namespace twin::models::detail {
const char* builtin_models_dir() { return TWIN_MODELS_DIR; }
}  // namespace twin::models::detail
