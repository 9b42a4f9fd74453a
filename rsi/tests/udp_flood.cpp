// A third sender for the loopback tests: forged <Rob>s and <Sen>s and junk, at a
// given rate to each target, until SIGTERM or --seconds. Python cannot hold
// 20,000 datagrams a second to two ports on a loaded two-core machine, and a
// flood weaker than asked would let a test pass that should not, so this tool
// measures the rate it achieved and prints it as one JSON line when it ends.
//   udp_flood --to ADDR:PORT [--to ...] --rate N --seed S [--ready FILE] [--seconds T]
#include <time.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "twin/rsi/udp.hpp"

namespace {

volatile std::sig_atomic_t stop = 0;

double now_s() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + t.tv_nsec * 1e-9;
}

// What a forger on the cell's network sends: <Rob>s in random poses and in the
// motion's own (conf1, A2 anywhere), <Sen>s with corrections, a Stop and random
// IPOCs, and cut or binary junk. Built once, so sending costs only the syscall.
std::vector<std::string> forgeries(std::mt19937_64* rng, int count) {
  std::uniform_real_distribution<double> any(-180, 180), a2(-135, -20), e1(-4000, 0), small(-1, 1);
  const std::vector<std::string> junk = {"<Rob><AIPos A1=", std::string(80, '\xff'), "", "<Sen Type=\"TwinKR210\">"};
  std::vector<std::string> out;
  char text[1024];
  for (int k = 0; k < count; ++k) {
    const double kind = std::uniform_real_distribution<double>(0, 1)(*rng);
    const auto ipoc = static_cast<unsigned long long>((*rng)() % (1ull << 40));
    if (kind < 0.6) {
      const bool in_pose = kind < 0.3;
      const double q[6] = {in_pose ? 0 : any(*rng), in_pose ? a2(*rng) : any(*rng), in_pose ? 48 : any(*rng),
                           in_pose ? -180 : any(*rng), in_pose ? -35 : any(*rng), in_pose ? 30 : any(*rng)};
      std::snprintf(text, sizeof text,
                    "<Rob Type=\"KUKA\"><RIst X=\"0\" Y=\"0\" Z=\"0\" A=\"0\" B=\"0\" C=\"0\"/><AIPos A1=\"%.6f\" "
                    "A2=\"%.6f\" A3=\"%.6f\" A4=\"%.6f\" A5=\"%.6f\" A6=\"%.6f\"/><EIPos E1=\"%.6f\"/><Delay D=\"0\"/>"
                    "<IPOC>%llu</IPOC></Rob>",
                    q[0], q[1], q[2], q[3], q[4], q[5], in_pose ? -4000 : e1(*rng), ipoc);
    } else if (kind < 0.85) {
      std::snprintf(text, sizeof text,
                    "<Sen Type=\"TwinKR210\"><AK A1=\"%.6f\" A2=\"%.6f\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"0\"/>"
                    "<Stop>%d</Stop><IPOC>%llu</IPOC></Sen>",
                    small(*rng), small(*rng), kind < 0.7 ? 1 : 0, ipoc);
    } else {
      out.push_back(junk[(*rng)() % junk.size()]);
      continue;
    }
    out.emplace_back(text);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<twin::rsi::Endpoint> to;
  double rate = 0, seconds = 600;
  unsigned long long seed = 1;
  const char* ready = nullptr;
  for (int k = 1; k + 1 < argc; k += 2) {
    const std::string option = argv[k], value = argv[k + 1];
    if (option == "--to") to.push_back(twin::rsi::Endpoint::parse(value, "--to"));
    else if (option == "--rate") rate = std::atof(value.c_str());
    else if (option == "--seed") seed = std::strtoull(value.c_str(), nullptr, 10);
    else if (option == "--ready") ready = argv[k + 1];
    else if (option == "--seconds") seconds = std::atof(value.c_str());
    else return std::fprintf(stderr, "udp_flood: unknown option %s\n", option.c_str()), 2;
  }
  if (to.empty() || !(rate > 0)) return std::fprintf(stderr, "udp_flood: needs --to and --rate > 0\n"), 2;
  std::signal(SIGTERM, [](int) { stop = 1; });
  std::signal(SIGINT, [](int) { stop = 1; });
  std::mt19937_64 rng(seed);
  const std::vector<std::string> pool = forgeries(&rng, 4096);
  twin::rsi::UdpSocket socket(twin::rsi::Endpoint::parse("127.0.0.1:0", "--from"));
  std::vector<long> sent(to.size(), 0);
  // A stall (the machine busy elsewhere) is not made up with a burst: at most
  // 10 ms of backlog is sent, so the achieved rate shows what the flood lacked.
  const long burst = static_cast<long>(rate / 100) + 1;
  long scheduled = 0;
  const double t0 = now_s();
  double t = t0;
  while (!stop && (t = now_s()) - t0 < seconds) {
    const long due = static_cast<long>((t - t0) * rate);
    if (due - scheduled > burst) scheduled = due - burst;
    for (; scheduled < due; ++scheduled)
      for (size_t p = 0; p < to.size(); ++p) {
        const std::string& d = pool[rng() % pool.size()];
        sent[p] += socket.send_to(to[p], d.data(), d.size());
      }
    if (ready && sent[0] > 0) std::fclose(std::fopen(ready, "w")), ready = nullptr;
    const timespec pause{0, 100000};
    nanosleep(&pause, nullptr);
  }
  const double elapsed = t - t0;
  std::printf("{\"seed\": %llu, \"rate_asked\": %.0f, \"seconds\": %.3f, \"targets\": [", seed, rate, elapsed);
  for (size_t p = 0; p < to.size(); ++p)
    std::printf("%s{\"to\": \"%s\", \"sent\": %ld, \"rate\": %.0f}", p ? ", " : "", to[p].str().c_str(), sent[p],
                sent[p] / elapsed);
  std::printf("]}\n");
  return 0;
}
