// MuJoCo's global error and warning handlers.
#include <atomic>
#include <cstdio>
#include <cstdlib>

#include "twin/models/robot.hpp"

namespace twin::models {
namespace {

std::atomic<int> g_warnings{0};

void default_sink(const char* message) { std::fprintf(stderr, "mujoco warning: %s\n", message); }

std::atomic<void (*)(const char*)> g_sink{&default_sink};

// MuJoCo requires that its error handler does not return.
void on_error(const char* message) {
  std::fprintf(stderr, "mujoco error: %s\n", message);
  std::fflush(stderr);
  std::exit(3);
}

void on_warning(const char* message) {
  ++g_warnings;
  g_sink.load()(message);
}

}  // namespace

void install_mujoco_handlers() {
  mju_user_error = &on_error;
  mju_user_warning = &on_warning;
}

int mujoco_warning_count() { return g_warnings.load(); }

void set_mujoco_warning_sink(void (*sink)(const char*)) {
  g_sink.store(sink ? sink : &default_sink);
}

}  // namespace twin::models
