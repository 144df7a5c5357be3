// The motion computer without Python: a plain C++ program linked against the installed
// hexapilot package (find_package(hexapilot), target hexapilot::core).
//
// It runs the computer at 1 kHz on 127.0.0.1 in DOF mode against the simulated drive (a 5 ms
// delay and a 20 Hz lag per crank), and plays the host itself from a second thread: hexapilot
// input packets at 60 Hz, an engage command, a slow sway about neutral, then a park command.
// At the end it prints the session's summary (session.json's content) and exits 0 if the
// platform engaged, cued and settled again without a fault.
//
//   motion_computer_example [--seconds S] [--out DIR]
#include <hexapilot/adapter.hpp>
#include <hexapilot/motion_computer.hpp>
#include <hexapilot/packets.hpp>
#include <hexapilot/udp.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

using namespace hexapilot;

namespace {

// The host: 60 Hz DOF packets of a sway (2 cm of surge and heave, 3 deg of roll at 0.3 Hz),
// engaging first and parking for the last `park_for` seconds.
void play_host(uint16_t port, double seconds, double park_for, std::atomic<bool>& stop) {
  UdpSender tx(UdpAddress::parse("127.0.0.1:" + std::to_string(port)));
  std::array<uint8_t, kHostPacketSize> pkt;
  const double rate = 60.0, w = 2.0 * kPi * 0.3;
  const auto t0 = std::chrono::steady_clock::now();
  for (uint32_t k = 0; !stop.load(); ++k) {
    const double t = k / rate;
    if (t > seconds) break;
    HostSample s;
    s.mode = HostMode::dof;
    s.seq = k;
    s.time = t;
    s.command = k == 10                  ? HostCommand::engage
                : t > seconds - park_for ? HostCommand::park
                                         : HostCommand::none;
    const double a = std::sin(w * t), b = std::cos(w * t);
    s.pose[0] = 0.02 * a, s.pose[2] = 0.02 * b - 0.02, s.pose[4] = 3.0 * kDeg * a;
    s.pose_rate[0] = 0.02 * w * b, s.pose_rate[2] = -0.02 * w * a, s.pose_rate[4] = 3.0 * kDeg * w * b;
    encode_host_packet(s, pkt);
    tx.send(pkt.data(), pkt.size());
    std::this_thread::sleep_until(t0 + std::chrono::duration<double>((k + 1) / rate));
  }
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 10.0;
  std::string out;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) {
      out = argv[++i];
    } else {
      std::fprintf(stderr, "usage: %s [--seconds S] [--out DIR]\n", argv[0]);
      return 2;
    }
  }
  if (!(seconds >= 2.0)) {
    std::fprintf(stderr, "--seconds must be >= 2 (the engage and the park take about a second each)\n");
    return 2;
  }

  const Platform platform;  // the prototype
  SimulatedAdapterSettings drive;
  drive.delay = 0.005;
  drive.bandwidth = 20.0;
  SimulatedAdapter adapter(drive);

  ComputerSettings s;
  s.motion.format = HostFormat::hexapilot;
  s.motion.mode = HostMode::dof;
  s.motion.sequencer.engage_after = 0;  // the host sends engage
  s.motion.sequencer.fade_time = 0.3;
  s.motion.sequencer.translation = {0.5, 2.0, 20.0};  // a brisk rise: under a second
  s.motion.sequencer.rotation = {1.0, 4.0, 40.0};
  s.listen = "127.0.0.1:0";
  s.out = out;
  s.duration = seconds + 1.0;
  s.platform = "prototype";
  MotionComputer computer(platform, nullptr, &adapter, s);  // DOF with an adapter needs no pipeline
  computer.start();

  std::atomic<bool> stop{false};
  std::thread host(play_host, computer.port(), seconds, std::min(2.0, 0.4 * seconds), std::ref(stop));
  computer.wait(seconds + 2.0);
  stop.store(true);
  host.join();
  computer.stop();

  const std::string summary = computer.summary_json();
  std::printf("%s", summary.c_str());
  const bool engaged = summary.find("\"state\": \"engaged\"") != std::string::npos;
  const bool settled = computer.state() == MotionState::settled;
  const bool faulted = summary.find("\"faults\": []") == std::string::npos;
  std::printf("engaged: %s, settled at the end: %s, faults: %s\n", engaged ? "yes" : "no",
              settled ? "yes" : "no", faulted ? "yes" : "no");
  return engaged && settled && !faulted ? 0 : 1;
}
