// The ancf rig protocol (docs/protocol.md): CRC-32, COBS, frames, the streaming decoder.
//
// Plain C++ with no Arduino dependency, so that scripts/test-firmware.sh compiles this very
// file with the host's g++ and checks it against docs/protocol-vectors.txt, the same bytes the
// Rust codec (crates/ancf-hw) is checked against. No heap, no exceptions, fixed buffers.
#ifndef ANCF_PROTOCOL_H
#define ANCF_PROTOCOL_H

#include <stddef.h>
#include <stdint.h>

namespace ancf {

const uint8_t PROTOCOL_VERSION = 1;
const uint8_t MAX_SECTIONS = 8;

const size_t MAX_PAYLOAD = 64;
const size_t OVERHEAD = 2 + 4;                    // kind, seq, crc32
const size_t MAX_FRAME = MAX_PAYLOAD + OVERHEAD;  // decoded
const size_t MAX_ENCODED = MAX_FRAME + MAX_FRAME / 254 + 1;
const size_t MAX_WIRE = MAX_ENCODED + 1;          // with the 0x00 delimiter

// Frame kinds. A reply's kind is the request's with the top bit set.
const uint8_t KIND_HELLO = 0x01;
const uint8_t KIND_SET_PRESSURES = 0x02;
const uint8_t KIND_VENT_ALL = 0x03;
const uint8_t KIND_GET_STATUS = 0x04;
const uint8_t KIND_HEARTBEAT = 0x05;
const uint8_t KIND_REPLY = 0x80;
const uint8_t KIND_ERROR = 0xFF;

// Error codes of an ERROR reply.
const uint8_t ERR_UNSUPPORTED_VERSION = 1;  // detail: the device's version
const uint8_t ERR_UNKNOWN_KIND = 2;         // detail: the kind
const uint8_t ERR_BAD_LENGTH = 3;           // detail: the expected payload length
const uint8_t ERR_NOT_ARMED = 4;            // SET_PRESSURES outside a session

// Sticky fault flags (cleared by HELLO, which still reports them).
const uint16_t FAULT_WATCHDOG = 0x0001;
const uint16_t FAULT_CLAMPED = 0x0002;
const uint16_t FAULT_BAD_FRAME = 0x0004;
const uint16_t FAULT_RX_OVERFLOW = 0x0008;
const uint16_t FAULT_BAD_REQUEST = 0x0010;
const uint16_t FAULT_RESET_WATCHDOG = 0x0020;
const uint16_t FAULT_RESET_BROWNOUT = 0x0040;

// CRC-32/ISO-HDLC (zlib): reflected 0xEDB88320, init and final XOR 0xFFFFFFFF.
uint32_t crc32(const uint8_t* data, size_t n);

// Canonical COBS. `dst` needs n + n / 254 + 1 bytes. Returns the encoded length.
size_t cobs_encode(const uint8_t* src, size_t n, uint8_t* dst);
// Strict COBS decoding into at most `cap` bytes; false if malformed or too long.
bool cobs_decode(const uint8_t* src, size_t n, uint8_t* dst, size_t cap, size_t* out_len);

struct Frame {
  uint8_t kind;
  uint8_t seq;
  uint8_t len;
  uint8_t payload[MAX_PAYLOAD];
};

// Encodes kind, seq, payload and CRC with COBS, then the delimiter, into `out` (MAX_WIRE
// bytes). Returns the number of bytes, 0 if the payload is too long.
size_t frame_encode(uint8_t kind, uint8_t seq, const uint8_t* payload, size_t n, uint8_t* out);

enum FrameResult { FRAME_NONE = 0, FRAME_OK, FRAME_BAD, FRAME_TOO_LONG };

// Decodes an encoded frame given without its delimiter and checks its CRC.
FrameResult frame_decode(const uint8_t* encoded, size_t n, Frame* out);

// Reassembles frames from the byte stream; a frame longer than MAX_ENCODED is dropped whole.
class FrameDecoder {
 public:
  FrameDecoder() : len_(0), overflow_(false) {}
  void reset() {
    len_ = 0;
    overflow_ = false;
  }
  // At a delimiter: FRAME_OK (and *out), FRAME_BAD or FRAME_TOO_LONG; else FRAME_NONE.
  FrameResult push(uint8_t byte, Frame* out);

 private:
  uint8_t buf_[MAX_ENCODED];
  uint8_t len_;
  bool overflow_;
};

}  // namespace ancf

#endif
