// The anchor side of `sroc bench`'s anchor protocol (version 1; BENCHMARKS.md, "Anchor
// protocol"): command line `--info` | `--seconds S` | `--only NAME --calls N`, a header of
// comment lines (`# sroc-anchor 1`, `# anchor <name>`, `# robot <name>`) and one row
// `<item> <min> <median> <max> ns` per item: ns per call over batches of at least 20 µs,
// for about S seconds per item, cycling through a pool of 1024 states (index k & 1023).
#pragma once
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace anchor {

constexpr int POOL = 1024;

struct Harness {
  double seconds = 0.5;
  std::string only;
  long long calls = 0;
  bool info = false, found = false;
  double sink = 0;  // results accumulate here so that no call is optimised away

  Harness(int argc, char** argv, const std::string& anchor, const std::string& robot) {
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) usage(argv[0], (a + ": expected a value").c_str());
        return argv[++i];
      };
      if (a == "--info") info = true;
      else if (a == "--seconds") {
        std::string v = value();
        char* end = nullptr;
        seconds = std::strtod(v.c_str(), &end);
        if (*end || !(seconds > 0 && seconds <= 600)) usage(argv[0], "--seconds: expected a time in (0, 600] s");
      } else if (a == "--only") only = value();
      else if (a == "--calls") {
        std::string v = value();
        char* end = nullptr;
        calls = std::strtoll(v.c_str(), &end, 10);
        if (*end || calls < 0) usage(argv[0], "--calls: expected a count >= 0");
      } else usage(argv[0], ("unknown argument " + a).c_str());
    }
    if (only.empty()) std::printf("# sroc-anchor 1\n# anchor %s\n# robot %s\n", anchor.c_str(), robot.c_str());
    if (info) std::exit(0);
  }

  [[noreturn]] static void usage(const char* prog, const char* msg) {
    std::fprintf(stderr, "error: %s\nusage: %s [--info] [--seconds S] [--only NAME --calls N]\n", msg, prog);
    std::exit(2);
  }

  // Times `f(k)` (k: pool index), or runs it `calls` times if it is the `--only` item.
  template <class F>
  void item(const char* name, F&& f) {
    if (!only.empty()) {
      if (only == name) {
        found = true;
        for (long long i = 0; i < calls; ++i) f(int(i & (POOL - 1)));
      }
      return;
    }
    using clock = std::chrono::steady_clock;
    auto since = [](clock::time_point t) { return std::chrono::duration<double, std::nano>(clock::now() - t).count(); };
    long long batch = 1, k = 0;
    for (;;) {
      auto t = clock::now();
      for (long long i = 0; i < batch; ++i) f(int(k++ & (POOL - 1)));
      if (since(t) >= 20e3 || batch >= (1 << 24)) break;
      batch *= 2;
    }
    for (long long i = 0; i < batch; ++i) f(int(k++ & (POOL - 1)));  // warm-up batch
    std::vector<double> ns;
    auto start = clock::now();
    while (since(start) < seconds * 1e9 || ns.size() < 5) {
      auto t = clock::now();
      for (long long i = 0; i < batch; ++i) f(int(k++ & (POOL - 1)));
      ns.push_back(since(t) / double(batch));
    }
    std::sort(ns.begin(), ns.end());
    std::printf("%s %.1f %.1f %.1f ns\n", name, ns.front(), ns[ns.size() / 2], ns.back());
    std::fflush(stdout);
  }

  int finish() {
    if (!only.empty() && !found) {
      std::fprintf(stderr, "error: --only %s: no such item\n", only.c_str());
      return 2;
    }
    if (only.empty() && std::isfinite(sink)) std::printf("# sink %g\n", sink);
    return 0;
  }
};

}  // namespace anchor
