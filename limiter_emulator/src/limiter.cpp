#include "twin/limiter/limiter.hpp"

namespace twin::limiter {

const char* to_string(Status status) {
  switch (status) {
    case Status::kOk: return "ok";
    case Status::kInvalidInput: return "invalid input";
    case Status::kOutsideModel: return "state outside the model's range";
  }
  return "unknown";
}

}  // namespace twin::limiter
