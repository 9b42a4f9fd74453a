#include <csignal>

#include "twin/renders/render_job.hpp"

namespace twin::renders {
namespace {

volatile std::sig_atomic_t g_received = 0;
constexpr int kSignals[] = {SIGINT, SIGTERM};
struct sigaction g_previous[2];
bool g_installed[2] = {false, false};

extern "C" void note_signal(int signal) { g_received = signal; }

}  // namespace

SignalStop::SignalStop() {
  g_received = 0;
  for (int k = 0; k < 2; ++k) {
    sigaction(kSignals[k], nullptr, &g_previous[k]);
    g_installed[k] = g_previous[k].sa_handler != SIG_IGN;
    if (!g_installed[k]) continue;
    struct sigaction action = {};
    action.sa_handler = note_signal;
    // Writes into ffmpeg's pipe go on: the job stops between two pictures, not inside one.
    action.sa_flags = SA_RESTART;
    sigemptyset(&action.sa_mask);
    sigaction(kSignals[k], &action, nullptr);
  }
}

SignalStop::~SignalStop() {
  for (int k = 0; k < 2; ++k)
    if (g_installed[k]) sigaction(kSignals[k], &g_previous[k], nullptr);
}

int SignalStop::received() const { return g_received; }

void SignalStop::end_by_received() const {
  const int signal = g_received;
  if (signal == 0) return;
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

}  // namespace twin::renders
