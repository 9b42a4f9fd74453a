// What an RSI endpoint process asks of its host, on the robot's side and the
// sensor's alike: a real-time slot for its cycle and a log of what crossed the wire.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

namespace twin::rsi {

// A late answer at speed is a controlled stop (HOLDON halts the command), so an
// endpoint that shares its cores runs at a real-time priority with its memory
// locked (no page faults mid-cycle), as a sensor PC does. 0 leaves the process as
// it is. Throws std::invalid_argument / std::runtime_error naming --rt-priority.
void enter_realtime(int priority);

// Every exchanged datagram, one line each: seconds since the start, direction, text.
// A write that fails (a full disk) is remembered, not thrown, since add() runs
// inside the cycle: the endpoint checks failed() and ends the run, so that a log
// is never silently cut short.
class MessageLog {
 public:
  // Empty path: no log. Throws std::runtime_error naming the file it cannot create.
  explicit MessageLog(const std::string& path);
  ~MessageLog();
  MessageLog(const MessageLog&) = delete;
  MessageLog& operator=(const MessageLog&) = delete;

  void add(double t, const char* direction, const char* data, size_t n);
  bool failed() const { return failed_; }
  // Flushes and closes; throws std::runtime_error naming the file if any write failed.
  void close();

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  bool failed_ = false;
};

}  // namespace twin::rsi
