#include "twin/rsi/host.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace twin::rsi {

void enter_realtime(int priority) {
  if (priority == 0) return;
  if (priority < 1 || priority > 99) throw std::invalid_argument("--rt-priority: expected 1..99 (0 = off)");
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) != 0)
    throw std::runtime_error(std::string("--rt-priority: SCHED_FIFO refused (") + std::strerror(errno) +
                             "; needs root or CAP_SYS_NICE)");
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    throw std::runtime_error(std::string("--rt-priority: cannot lock memory (") + std::strerror(errno) + ")");
}

MessageLog::MessageLog(const std::string& path) : path_(path) {
  if (path.empty()) return;
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error(path + ": cannot write the message log (" + std::strerror(errno) + ")");
}

MessageLog::~MessageLog() {
  if (file_) std::fclose(file_);
}

void MessageLog::add(double t, const char* direction, const char* data, size_t n) {
  if (file_ && std::fprintf(file_, "%.6f %s %.*s\n", t, direction, static_cast<int>(n), data) < 0) failed_ = true;
}

void MessageLog::close() {
  if (!file_) return;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (failed_ || !closed) throw std::runtime_error(path_ + ": the message log could not be written in full (--log)");
}

}  // namespace twin::rsi
