// See ancf_protocol.h. A port of crates/ancf-hw/src/{crc,cobs,frame}.rs.
#include "ancf_protocol.h"

#include <string.h>

namespace ancf {

uint32_t crc32(const uint8_t* data, size_t n) {
  uint32_t crc = 0xFFFFFFFFUL;
  for (size_t i = 0; i < n; i++) {
    crc ^= data[i];
    for (uint8_t bit = 0; bit < 8; bit++) {
      // Shift, and XOR the polynomial if a 1 fell out (bit by bit: no 1 KiB table in RAM).
      crc = (crc >> 1) ^ (0xEDB88320UL & (0UL - (crc & 1UL)));
    }
  }
  return ~crc;
}

size_t cobs_encode(const uint8_t* src, size_t n, uint8_t* dst) {
  size_t code_at = 0;  // where the current block's code byte goes
  size_t out = 1;      // next data byte
  uint8_t code = 1;    // 1 + data bytes in the current block
  for (size_t i = 0; i < n; i++) {
    uint8_t b = src[i];
    if (b != 0) {
      dst[out++] = b;
      code++;
    }
    if (b == 0 || code == 0xFF) {
      dst[code_at] = code;
      code = 1;
      code_at = out;
      // A full block at the very end of the input opens no new block.
      if (b == 0 || i + 1 < n) out++;
    }
  }
  if (code_at < out) dst[code_at] = code;
  return out;
}

bool cobs_decode(const uint8_t* src, size_t n, uint8_t* dst, size_t cap, size_t* out_len) {
  size_t i = 0;
  size_t out = 0;
  while (i < n) {
    size_t code = src[i];
    if (code == 0) return false;
    i++;
    size_t run = code - 1;
    if (i + run > n) return false;    // code points past the end
    if (out + run > cap) return false;  // too long
    for (size_t k = 0; k < run; k++) {
      if (src[i + k] == 0) return false;
      dst[out++] = src[i + k];
    }
    i += run;
    if (code < 0xFF && i < n) {
      if (out >= cap) return false;
      dst[out++] = 0;
    }
  }
  *out_len = out;
  return true;
}

size_t frame_encode(uint8_t kind, uint8_t seq, const uint8_t* payload, size_t n, uint8_t* out) {
  if (n > MAX_PAYLOAD) return 0;
  uint8_t raw[MAX_FRAME];
  raw[0] = kind;
  raw[1] = seq;
  if (n) memcpy(raw + 2, payload, n);
  uint32_t c = crc32(raw, n + 2);
  for (uint8_t k = 0; k < 4; k++) raw[n + 2 + k] = (uint8_t)(c >> (8 * k));
  size_t m = cobs_encode(raw, n + 6, out);
  out[m] = 0;
  return m + 1;
}

FrameResult frame_decode(const uint8_t* encoded, size_t n, Frame* f) {
  if (n > MAX_ENCODED) return FRAME_TOO_LONG;
  uint8_t raw[MAX_FRAME];
  size_t m = 0;
  if (!cobs_decode(encoded, n, raw, sizeof raw, &m)) return FRAME_BAD;
  if (m < OVERHEAD) return FRAME_BAD;
  size_t body = m - 4;
  uint32_t want = (uint32_t)raw[body] | ((uint32_t)raw[body + 1] << 8) |
                  ((uint32_t)raw[body + 2] << 16) | ((uint32_t)raw[body + 3] << 24);
  if (crc32(raw, body) != want) return FRAME_BAD;
  f->kind = raw[0];
  f->seq = raw[1];
  f->len = (uint8_t)(body - 2);
  if (f->len) memcpy(f->payload, raw + 2, f->len);
  return FRAME_OK;
}

FrameResult FrameDecoder::push(uint8_t byte, Frame* out) {
  if (byte != 0) {
    if (len_ < MAX_ENCODED) {
      buf_[len_++] = byte;
    } else {
      overflow_ = true;
    }
    return FRAME_NONE;
  }
  FrameResult r;
  if (overflow_) {
    r = FRAME_TOO_LONG;
  } else if (len_ == 0) {
    r = FRAME_NONE;  // an empty frame: a sender flushing the line
  } else {
    r = frame_decode(buf_, len_, out);
  }
  reset();
  return r;
}

}  // namespace ancf
