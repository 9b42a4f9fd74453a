// twin import: RSI traffic (a message log of twin serve/drive, or a pcap capture
// of a cell's RSI port, as the thesis took with Wireshark) into a recording CSV,
// so that real-cell data enters the learned Limiter's pipeline unchanged.
#include <pcap/pcap.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/rsi/message.hpp"

namespace twin::app {
namespace {

using models::kAxes;

struct Sample {
  std::uint64_t ipoc;
  models::JointVector q;  // KUKA units
};

bool add_robot_message(std::string_view text, std::vector<Sample>* out) {
  rsi::RobotMessage m;
  if (rsi::parse_robot_message(text, &m) != rsi::ParseStatus::kOk || !m.aipos.present) return false;
  Sample s{m.ipoc, {}};
  for (int i = 0; i < 6; ++i) s.q[i] = m.aipos.v[i];
  s.q[models::kE1] = m.eipos.present ? m.eipos.v[0] : 0;
  // A capture may hold each message twice (both directions of a bridge): keep one.
  if (!out->empty() && out->back().ipoc == s.ipoc) return true;
  out->push_back(s);
  return true;
}

// Lines "<time> <direction> <message>" as MessageLog writes them; robot messages
// are "rob>" (the robot's log) or "<rob" (the sensor's).
std::vector<Sample> read_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<Sample> samples;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::istringstream fields(line);
    std::string time, direction;
    if (!(fields >> time >> direction)) throw std::runtime_error(path + ":" + std::to_string(n) + ": expected \"<time> <direction> <message>\"");
    if (direction != "rob>" && direction != "<rob") continue;
    const size_t at = line.find('<', line.find(direction) + direction.size());
    if (at == std::string::npos || !add_robot_message(std::string_view(line).substr(at), &samples))
      throw std::runtime_error(path + ":" + std::to_string(n) + ": not a <Rob> message with AIPos and IPOC");
  }
  return samples;
}

// A capture (pcap or pcapng, through libpcap): the UDP payloads to or from `port`
// (0 = any) that are <Rob>.
std::vector<Sample> read_pcap(const std::string& path, int port) {
  char why[PCAP_ERRBUF_SIZE] = "";
  const std::unique_ptr<pcap_t, void (*)(pcap_t*)> capture(pcap_open_offline(path.c_str(), why), pcap_close);
  if (!capture) throw std::runtime_error(path + ": not a pcap or pcapng capture (" + why + ")");
  const int link = pcap_datalink(capture.get());
  if (link != DLT_EN10MB && link != DLT_NULL && link != DLT_LOOP && link != DLT_LINUX_SLL && link != DLT_RAW &&
      link != DLT_IPV4)
    throw std::runtime_error(path + ": link type " + std::to_string(link) +
                             " is not read (Ethernet, loopback, Linux cooked, raw IP are)");
  std::vector<Sample> samples;
  pcap_pkthdr* header;
  const unsigned char* p;
  int packet = 0, status;
  while ((status = pcap_next_ex(capture.get(), &header, &p)) == 1) {
    ++packet;
    const size_t n = header->caplen;
    size_t offset = 0;
    if (link == DLT_EN10MB) {
      offset = 14;
      if (n >= 18 && p[12] == 0x81 && p[13] == 0x00) offset = 18;  // a VLAN tag
      if (n < offset || p[offset - 2] != 0x08 || p[offset - 1] != 0x00) continue;  // not IPv4
    } else if (link == DLT_NULL || link == DLT_LOOP) {
      offset = 4;
    } else if (link == DLT_LINUX_SLL) {
      offset = 16;
    }
    if (offset + 20 > n || (p[offset] >> 4) != 4 || p[offset + 9] != 17) continue;  // IPv4 UDP only
    const size_t ip_header = (p[offset] & 0x0f) * 4, udp = offset + ip_header;
    if (udp + 8 > n) continue;
    const int source = (p[udp] << 8) | p[udp + 1], destination = (p[udp + 2] << 8) | p[udp + 3];
    if (port != 0 && source != port && destination != port) continue;
    const std::string_view payload(reinterpret_cast<const char*>(p + udp + 8), n - udp - 8);
    add_robot_message(payload, &samples);  // <Sen> and anything else is not a sample
  }
  if (status == PCAP_ERROR)
    throw std::runtime_error(path + ": after packet " + std::to_string(packet) + ": " + pcap_geterr(capture.get()));
  return samples;
}

}  // namespace

void register_import(CLI::App& app) {
  auto* cmd = app.add_subcommand("import", "RSI traffic (a message log or a pcap capture) into a recording CSV");
  struct Options {
    std::string log, pcap, out, joints;
    int port = 0;
    double payload = -1;
    std::string pose = "custom";
    bool json = false;
  };
  auto* o = new Options;
  cmd->add_option("--log", o->log, "a message log of twin serve or twin drive (--log)");
  cmd->add_option("--pcap", o->pcap, "a pcap capture of the RSI traffic");
  cmd->add_option("--port", o->port, "pcap: the RSI port (the config's PORT; 0 = any)")->capture_default_str();
  cmd->add_option("--out", o->out, "the recording (CSV)")->required();
  cmd->add_option("--payload", o->payload, "payload of the recorded motion, kg (the recording's metadata)")->required();
  cmd->add_option("--joint", o->joints, "the moving axes (default: those that moved more than 0.5 deg or mm)");
  cmd->add_option("--pose", o->pose, "the pose's name for the metadata")->capture_default_str();
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o] {
    guarded("import", [&] {
      if (o->log.empty() == o->pcap.empty()) throw std::invalid_argument("--log or --pcap: expected exactly one");
      if (!(o->payload >= 0 && o->payload <= 210)) throw std::invalid_argument("--payload: expected 0..210 kg");
      const std::string source = o->log.empty() ? o->pcap : o->log;
      const std::vector<Sample> samples = o->log.empty() ? read_pcap(o->pcap, o->port) : read_log(o->log);
      if (samples.size() < 4) throw std::runtime_error(source + ": fewer than 4 <Rob> messages with AIPos");
      limiter::Recording r;
      limiter::RecordingMeta& m = r.meta;
      const std::uint64_t step = samples[1].ipoc - samples[0].ipoc;
      if (step == 0) throw std::runtime_error(source + ": the first two IPOCs are equal");
      m.dt_s = step / 1000.0;  // IPOC counts milliseconds
      m.pose = o->pose;
      m.payload_kg = o->payload;
      m.limiter = "imported";
      m.start_kuka = samples.front().q;
      // The target: the farthest the axes got from the start.
      double farthest = -1;
      models::JointVector range{};
      for (const Sample& s : samples) {
        double d = 0;
        for (int i = 0; i < kAxes; ++i) {
          d += std::abs(s.q[i] - m.start_kuka[i]);
          range[i] = std::max(range[i], std::abs(s.q[i] - m.start_kuka[i]));
        }
        if (d > farthest) farthest = d, m.target_kuka = s.q;
      }
      if (o->joints.empty()) {
        for (int i = 0; i < kAxes; ++i)
          if (range[i] > 0.5) o->joints += (o->joints.empty() ? "" : ",") + std::string(models::axis_name(i));
        if (o->joints.empty()) throw std::runtime_error(source + ": no axis moved more than 0.5 deg or mm");
      }
      parse_joints(o->joints);
      m.joints = o->joints;
      for (const Sample& s : samples) {
        r.time_s.push_back((s.ipoc - samples.front().ipoc) / 1000.0);
        r.position_kuka.push_back(s.q);
      }
      for (size_t k = 1; k < samples.size(); ++k)
        if (samples[k].ipoc - samples[k - 1].ipoc != step)
          throw std::runtime_error(source + ": IPOC jumps from " + std::to_string(samples[k - 1].ipoc) + " to " +
                                   std::to_string(samples[k].ipoc) + " (a lost message: the recording would have a gap)");
      limiter::write_recording(o->out, r);
      const nlohmann::json summary = {{"file", o->out}, {"samples", samples.size()}, {"dt_s", m.dt_s},
                                      {"joints", m.joints}, {"source", source}};
      if (o->json) std::cout << summary.dump() << std::endl;
      else std::printf("import: %zu samples every %.0f ms of %s -> %s\n", samples.size(), m.dt_s * 1000, m.joints.c_str(),
                       o->out.c_str());
    });
  });
}

}  // namespace twin::app
