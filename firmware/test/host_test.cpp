// Host-side test of the firmware's protocol and device code against docs/protocol-vectors.txt,
// the vectors the Rust codec and device model are checked against too.
//
//   scripts/test-firmware.sh builds it with g++ from this file, ancf_protocol.cpp and
//   ancf_device.cpp, and runs it on docs/protocol-vectors.txt.
//
// Prints "N passed, 0 failed" and exits 0 when every vector matches.
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ancf_device.h"
#include "ancf_protocol.h"

using namespace ancf;

static int passed = 0, failed = 0;

static void check(bool ok, int line, const std::string& what) {
  if (ok) {
    passed++;
  } else {
    failed++;
    fprintf(stderr, "FAIL line %d: %s\n", line, what.c_str());
  }
}

static std::vector<uint8_t> hex(const std::string& s) {
  std::vector<uint8_t> v;
  if (s == "-") return v;
  for (size_t i = 0; i + 1 < s.size(); i += 2) v.push_back((uint8_t)strtoul(s.substr(i, 2).c_str(), 0, 16));
  return v;
}

static std::string tohex(const uint8_t* b, size_t n) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (size_t i = 0; i < n; i++) {
    s += d[b[i] >> 4];
    s += d[b[i] & 15];
  }
  return n ? s : "-";
}

static DeviceConfig default_config() {
  DeviceConfig c;
  c.sections = 2;
  c.max_hpa = 2000;
  c.default_watchdog_ms = 500;
  c.firmware[0] = 1;
  c.firmware[1] = 0;
  c.firmware[2] = 0;
  c.vent_ms = 250;
  c.deadtime_ms = 30;
  c.settle_ms = 30;
  return c;
}

// Random targets at random times: the safety rules hold on the device's outputs.
static void random_sequences() {
  uint32_t s = 12345;
  Device d;
  DeviceConfig cfg = default_config();
  d.begin(cfg, 0, RESET_POWER_ON);
  uint8_t out[MAX_WIRE];
  uint8_t hello[3] = {1, 0, 0};
  uint8_t w[MAX_WIRE];
  size_t n = frame_encode(KIND_HELLO, 1, hello, 3, w);
  for (size_t i = 0; i < n; i++) d.on_byte(w[i], 0, out);
  bool ok = true;
  uint16_t prev_valves = 0;
  uint32_t opened[2] = {0, 0};
  for (uint32_t t = 1; t < 200000 && ok; t++) {
    s = s * 1103515245u + 12345u;
    if ((s >> 16) % 97 == 0 || t % 200 == 0) {
      uint8_t p[4];
      for (int k = 0; k < 4; k++) {
        s = s * 1103515245u + 12345u;
        p[k] = (uint8_t)(s >> 16);
      }
      n = frame_encode(KIND_SET_PRESSURES, 2, p, 4, w);
      for (size_t i = 0; i < n; i++) d.on_byte(w[i], t, out);
    }
    d.tick(t);
    uint16_t v = d.valves();
    for (uint8_t i = 0; i < 2; i++) {
      uint8_t sv = (v >> (2 * i)) & 3, pv = (prev_valves >> (2 * i)) & 3;
      if (sv == 3) ok = false;                       // never both chambers
      if (pv != 0 && sv != 0 && sv != pv) ok = false;  // never a direct switch
      if (pv == 0 && sv != 0) opened[i] = t;
      if (d.output_hpa(i) > cfg.max_hpa) ok = false;  // the clamp
      if (d.output_hpa(i) > 0 && (sv == 0 || t - opened[i] < cfg.settle_ms)) ok = false;
      if (!ok) fprintf(stderr, "t = %u ms, section %u: valves %x -> %x, output %u\n", t, i + 1, pv, sv, d.output_hpa(i));
    }
    prev_valves = v;
  }
  check(ok, 0, "random sequences keep the switching rules");
}

int main(int argc, char** argv) {
  const char* path = argc > 1 ? argv[1] : "docs/protocol-vectors.txt";
  std::ifstream in(path);
  if (!in) {
    fprintf(stderr, "cannot read %s\n", path);
    return 2;
  }
  std::string text;
  int line = 0;
  Device dev;
  bool in_session = false;
  std::string session;
  uint32_t last = 0;
  int sessions = 0;
  while (std::getline(in, text)) {
    line++;
    std::istringstream ss(text);
    std::vector<std::string> w;
    std::string tok;
    while (ss >> tok) w.push_back(tok);
    if (w.empty() || w[0][0] == '#') continue;
    if (w[0] == "crc") {
      std::vector<uint8_t> d = hex(w[1]);
      char buf[16];
      snprintf(buf, sizeof buf, "%08lx", (unsigned long)crc32(d.data(), d.size()));
      check(w[2] == buf, line, "crc " + w[1] + " = " + buf);
    } else if (w[0] == "cobs") {
      std::vector<uint8_t> raw = hex(w[1]), enc = hex(w[2]);
      std::vector<uint8_t> out(raw.size() + raw.size() / 254 + 1);
      size_t n = cobs_encode(raw.data(), raw.size(), out.data());
      check(tohex(out.data(), n) == w[2], line, "cobs encode gives " + tohex(out.data(), n));
      std::vector<uint8_t> back(raw.size() + 1);
      size_t m = 0;
      bool ok = cobs_decode(enc.data(), enc.size(), back.data(), back.size(), &m);
      check(ok && tohex(back.data(), m) == w[1], line, "cobs decode");
    } else if (w[0] == "frame") {
      uint8_t kind = (uint8_t)strtoul(w[2].c_str(), 0, 16);
      uint8_t seq = (uint8_t)atoi(w[3].c_str());
      std::vector<uint8_t> payload = hex(w[4]), wire = hex(w[5]);
      uint8_t out[MAX_WIRE];
      size_t n = frame_encode(kind, seq, payload.data(), payload.size(), out);
      check(tohex(out, n) == w[5], line, w[1] + ": encode gives " + tohex(out, n));
      FrameDecoder d;
      Frame f;
      int frames = 0;
      bool ok = false;
      for (size_t i = 0; i < wire.size(); i++) {
        FrameResult r = d.push(wire[i], &f);
        if (r != FRAME_NONE) {
          frames++;
          ok = r == FRAME_OK && f.kind == kind && f.seq == seq && tohex(f.payload, f.len) == w[4];
        }
      }
      check(frames == 1 && ok, line, w[1] + ": decode");
    } else if (w[0] == "bad") {
      std::vector<uint8_t> wire = hex(w[2]);
      FrameDecoder d;
      Frame f;
      d.push(0, &f);
      int verdicts = 0;
      bool any_ok = false;
      for (size_t i = 0; i < wire.size(); i++) {
        FrameResult r = d.push(wire[i], &f);
        if (r != FRAME_NONE) verdicts++;
        if (r == FRAME_OK) any_ok = true;
      }
      check(verdicts > 0 && !any_ok, line, w[1] + ": must be rejected");
    } else if (w[0] == "session") {
      dev.begin(default_config(), 0, RESET_POWER_ON);
      dev.tick(0);
      last = 0;
      in_session = true;
      session = w[1];
    } else if (w[0] == "send" && in_session) {
      uint32_t t = (uint32_t)strtoul(w[1].c_str(), 0, 10);
      for (uint32_t s = last + 1; s < t; s++) dev.tick(s);
      std::vector<uint8_t> bytes = hex(w[2]);
      std::string reply;
      uint8_t out[MAX_WIRE];
      for (size_t i = 0; i < bytes.size(); i++) {
        size_t n = dev.on_byte(bytes[i], t, out);
        if (n) reply += tohex(out, n);
      }
      dev.tick(t);
      if (t > last) last = t;
      if (reply.empty()) reply = "-";
      check(reply == w[3], line, session + ": reply " + reply);
    } else if (w[0] == "expect" && in_session) {
      uint32_t t = (uint32_t)strtoul(w[1].c_str(), 0, 10);
      for (uint32_t s = last + 1; s <= t; s++) dev.tick(s);
      if (t > last) last = t;
      char got[64], want[64];
      snprintf(got, sizeof got, "%u %u %x %d", dev.output_hpa(0), dev.output_hpa(1), dev.valves(), dev.armed() ? 1 : 0);
      snprintf(want, sizeof want, "%s %s %s %s", w[2].c_str(), w[3].c_str(), w[4].c_str(), w[5].c_str());
      check(std::string(got) == want, line, session + " at " + w[1] + " ms: got " + got + ", want " + want);
    } else if (w[0] == "end") {
      in_session = false;
      sessions++;
    }
  }
  check(sessions >= 9, line, "too few sessions");
  random_sequences();
  printf("%d passed, %d failed\n", passed, failed);
  return failed ? 1 : 0;
}
