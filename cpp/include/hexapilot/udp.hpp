// The host link over UDP (IPv4), for the motion computer's loop thread: a non-blocking socket
// read with the kernel's arrival time of each datagram (SO_TIMESTAMPNS) and the kernel's count
// of datagrams it dropped because the socket's queue was full (SO_RXQ_OVFL); a non-blocking
// send. Opening a socket may throw (std::runtime_error naming the address and errno's text);
// receive and send never throw nor allocate, and return a status.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace hexapilot {

// "HOST:PORT" with HOST a dotted IPv4 address or "localhost"; throws std::invalid_argument
// naming what is wrong (no colon, a port outside 0..65535, a host that is not an address).
struct UdpAddress {
  uint32_t host = 0;  // network byte order
  uint16_t port = 0;  // host byte order
  static UdpAddress parse(const std::string& text);
  std::string str() const;
};

// Times on CLOCK_REALTIME (the clock of SO_TIMESTAMPNS) in nanoseconds.
int64_t realtime_ns();
// CLOCK_MONOTONIC in nanoseconds (the loop's clock).
int64_t monotonic_ns();

struct Datagram {
  static constexpr std::size_t kCapacity = 2048;  // larger datagrams are truncated (and refused by size)
  uint8_t data[kCapacity];
  std::size_t size = 0;    // bytes received (the datagram's real length, even when truncated)
  int64_t arrival_ns = 0;  // the kernel's arrival time, CLOCK_REALTIME [ns] (0 if not given)
  uint32_t from_host = 0;  // the sender, network byte order
  uint16_t from_port = 0;
};

enum class UdpStatus { ok, empty, error };

class UdpReceiver {
 public:
  // Binds a non-blocking socket to `address` with SO_TIMESTAMPNS, SO_RXQ_OVFL and a receive
  // buffer of `buffer_bytes`. Port 0 picks a free port (see port()).
  explicit UdpReceiver(const UdpAddress& address, int buffer_bytes = 1 << 20);
  ~UdpReceiver();
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;

  // One datagram if one is queued (ok), none (empty) or a socket error (error, errno kept).
  UdpStatus receive(Datagram& out);
  uint16_t port() const { return port_; }
  // Datagrams the kernel dropped on this socket's full queue since it was opened.
  uint32_t kernel_dropped() const { return dropped_; }
  int last_errno() const { return errno_; }

 private:
  int fd_ = -1;
  uint16_t port_ = 0;
  uint32_t dropped_ = 0;
  int errno_ = 0;
};

class UdpSender {
 public:
  explicit UdpSender(const UdpAddress& to);
  ~UdpSender();
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;
  // Sends without blocking; a full socket buffer or an unreachable peer (ECONNREFUSED from a
  // previous datagram) is counted, not an error of the caller: the stream is best effort.
  bool send(const uint8_t* data, std::size_t size);
  uint64_t sent() const { return sent_; }
  uint64_t failed() const { return failed_; }

 private:
  int fd_ = -1;
  uint64_t sent_ = 0, failed_ = 0;
};

}  // namespace hexapilot
