// UDP on loopback or a cell's network, as RSI uses it: the robot sends, the
// sensor binds and answers to the sender. Receiving waits with a timeout and
// allocates nothing.
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <string>

namespace twin::rsi {

struct Endpoint {
  sockaddr_in address{};
  // "ADDR:PORT" (IPv4 dotted quad); throws std::invalid_argument naming it.
  static Endpoint parse(const std::string& text, const std::string& option);
  std::string str() const;
  bool operator==(const Endpoint& o) const {
    return address.sin_addr.s_addr == o.address.sin_addr.s_addr && address.sin_port == o.address.sin_port;
  }
};

class UdpSocket {
 public:
  // Binds `local` (port 0 = any free one). Throws std::runtime_error naming it.
  explicit UdpSocket(const Endpoint& local);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  bool send_to(const Endpoint& to, const char* data, size_t length);
  // Waits up to timeout_us (< 0: forever). Returns the datagram's length (0: an
  // empty datagram, which a peer may send), kTimeout when none came (or a signal
  // woke the wait), -1 on an error; a datagram longer than `capacity` is
  // returned as capacity + 1.
  static constexpr long kTimeout = -2;
  long receive(char* buffer, size_t capacity, Endpoint* from, long timeout_us);
  Endpoint local() const;
  // The receive buffer asked for at bind, and the kernel's grant (its own
  // bookkeeping included: Linux reports twice what it allows for data).
  static constexpr int kReceiveBufferBytes = 8 << 20;
  int receive_buffer_bytes() const;

 private:
  int fd_ = -1;
};

}  // namespace twin::rsi
