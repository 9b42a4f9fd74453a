#include "twin/rsi/import.hpp"

#include <pcap/pcap.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "twin/core/checked_input.hpp"
#include "twin/rsi/message.hpp"

namespace twin::rsi {
namespace {

using models::kAxes;

struct Sample {
  std::uint64_t ipoc;
  models::JointVector q;    // KUKA units
  models::JointVector tau;  // gear torques, N m (E1 N), when has_torque
  bool has_torque;
};

bool add_robot_message(std::string_view text, std::vector<Sample>* out) {
  RobotMessage m;
  if (parse_robot_message(text, &m) != ParseStatus::kOk || !m.aipos.present) return false;
  Sample s{m.ipoc, {}, {}, m.torque.present};
  for (int i = 0; i < 6; ++i) s.q[i] = m.aipos.v[i], s.tau[i] = m.torque.v[i];
  s.q[models::kE1] = m.eipos.present ? m.eipos.v[0] : 0;
  s.tau[models::kE1] = m.torque_ext.v[0];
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
  long n = 0;
  while (core::read_line(in, line, path, ++n)) {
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


// The target: the farthest the axes got from the start; the moving axes, unless
// given: those whose range exceeds 0.5 deg or mm.
void fill_motion(const std::vector<Sample>& samples, const std::string& source, limiter::RecordingMeta* m) {
  m->start_kuka = samples.front().q;
  double farthest = -1;
  models::JointVector range{};
  for (const Sample& s : samples) {
    double d = 0;
    for (int i = 0; i < kAxes; ++i) {
      d += std::abs(s.q[i] - m->start_kuka[i]);
      range[i] = std::max(range[i], std::abs(s.q[i] - m->start_kuka[i]));
    }
    if (d > farthest) farthest = d, m->target_kuka = s.q;
  }
  if (!m->joints.empty()) return;
  for (int i = 0; i < kAxes; ++i)
    if (range[i] > 0.5) m->joints += (m->joints.empty() ? "" : ",") + std::string(models::axis_name(i));
  if (m->joints.empty()) throw std::runtime_error(source + ": no axis moved more than 0.5 deg or mm");
}

}  // namespace

bool ImportOptions::IsValid(std::string* why) const {
  if (log.empty() == pcap.empty()) return *why = "--log or --pcap: expected exactly one", false;
  if (!(payload_kg >= 0 && payload_kg <= 210)) return *why = "--payload: expected 0..210 kg", false;
  if (port < 0 || port > 65535) return *why = "--port: expected 0..65535", false;
  for (size_t at = 0; !joints.empty() && at != std::string::npos;) {
    const size_t comma = joints.find(',', at);
    const std::string name = joints.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    if (models::axis_index(name) < 0) return *why = "--joint: unknown joint \"" + name + "\" (expected A1..A6 or E1)", false;
    at = comma == std::string::npos ? comma : comma + 1;
  }
  return true;
}

limiter::Recording import_traffic(const ImportOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  const std::string& source = import_source(o);
  const std::vector<Sample> samples = o.log.empty() ? read_pcap(o.pcap, o.port) : read_log(o.log);
  if (samples.size() < 4) throw std::runtime_error(source + ": fewer than 4 <Rob> messages with AIPos");
  limiter::Recording r;
  limiter::RecordingMeta& m = r.meta;
  const std::uint64_t step = samples[1].ipoc - samples[0].ipoc;
  if (step == 0) throw std::runtime_error(source + ": the first two IPOCs are equal");
  m.dt_s = step / 1000.0;  // IPOC counts milliseconds
  m.pose = o.pose;
  m.payload_kg = o.payload_kg;
  m.limiter = "imported";
  m.joints = o.joints;
  fill_motion(samples, source, &m);
  for (size_t k = 1; k < samples.size(); ++k)
    if (samples[k].ipoc - samples[k - 1].ipoc != step)
      throw std::runtime_error(source + ": IPOC jumps from " + std::to_string(samples[k - 1].ipoc) + " to " +
                               std::to_string(samples[k].ipoc) + " (a lost message: the recording would have a gap)");
  // The gear torques go along when every message carried them.
  const bool torques = std::all_of(samples.begin(), samples.end(), [](const Sample& s) { return s.has_torque; });
  for (const Sample& s : samples) {
    r.time_s.push_back((s.ipoc - samples.front().ipoc) / 1000.0);
    r.position_kuka.push_back(s.q);
    if (torques) r.torque_nm.push_back(s.tau);
  }
  return r;
}

}  // namespace twin::rsi
