//! Consistent Overhead Byte Stuffing: the framing layer.
//!
//! COBS rewrites a frame so that it contains no `0x00` byte, at a cost of one byte per 254
//! (here: always exactly one, frames being shorter). A `0x00` on the wire therefore always
//! ends a frame, whatever came before it: a receiver that starts listening in the middle of
//! a frame, or after line noise, loses at most the frame in progress and is in step again at
//! the next `0x00`. No escape state, no length field that garbage could corrupt into a long
//! wait.
//!
//! The encoder is the canonical one (the reference C code of Cheshire & Baker, as given on
//! Wikipedia): a block of 254 non-zero bytes that ends the input is *not* followed by an
//! empty `0x01` block. The firmware's encoder does the same, so that both sides produce the
//! same bytes for the test vectors.

/// Why bytes could not be encoded or decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum CobsError {
    /// The output buffer is too small.
    BufferTooSmall,
    /// The encoded input contains a `0x00` (which only ever delimits frames).
    ZeroInFrame,
    /// A code byte points past the end of the input.
    Truncated,
}

impl core::fmt::Display for CobsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            CobsError::BufferTooSmall => "the COBS output buffer is too small",
            CobsError::ZeroInFrame => "a 0x00 byte inside a COBS frame",
            CobsError::Truncated => "a COBS code byte points past the end of the frame",
        })
    }
}

impl core::error::Error for CobsError {}

/// Most bytes that encoding `n` bytes can produce (without the delimiter).
pub const fn max_encoded_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// Encodes `src` into `dst` (no delimiter is written) and returns the encoded length.
///
/// ```
/// let mut out = [0u8; 8];
/// let n = ancf_hw::cobs::encode(&[0x11, 0x22, 0x00, 0x33], &mut out).unwrap();
/// assert_eq!(&out[..n], &[0x03, 0x11, 0x22, 0x02, 0x33]);
/// ```
pub fn encode(src: &[u8], dst: &mut [u8]) -> Result<usize, CobsError> {
    if dst.len() < max_encoded_len(src.len()) {
        return Err(CobsError::BufferTooSmall);
    }
    let mut code_at = 0; // where the current block's code byte goes
    let mut out = 1; // next data byte
    let mut code: u8 = 1; // 1 + data bytes in the current block
    for (i, &b) in src.iter().enumerate() {
        if b != 0 {
            dst[out] = b;
            out += 1;
            code += 1;
        }
        if b == 0 || code == 0xFF {
            dst[code_at] = code;
            code = 1;
            code_at = out;
            // A full block at the very end of the input opens no new block.
            if b == 0 || i + 1 < src.len() {
                out += 1;
            }
        }
    }
    if code_at < out {
        dst[code_at] = code;
    }
    Ok(out)
}

/// Decodes one frame (without its delimiter) from `src` into `dst`; returns its length.
///
/// ```
/// let mut out = [0u8; 8];
/// let n = ancf_hw::cobs::decode(&[0x03, 0x11, 0x22, 0x02, 0x33], &mut out).unwrap();
/// assert_eq!(&out[..n], &[0x11, 0x22, 0x00, 0x33]);
/// ```
pub fn decode(src: &[u8], dst: &mut [u8]) -> Result<usize, CobsError> {
    let mut i = 0;
    let mut out = 0;
    while i < src.len() {
        let code = src[i] as usize;
        if code == 0 {
            return Err(CobsError::ZeroInFrame);
        }
        i += 1;
        let run = code - 1;
        if i + run > src.len() {
            return Err(CobsError::Truncated);
        }
        if out + run > dst.len() {
            return Err(CobsError::BufferTooSmall);
        }
        for &b in &src[i..i + run] {
            if b == 0 {
                return Err(CobsError::ZeroInFrame);
            }
            dst[out] = b;
            out += 1;
        }
        i += run;
        if code < 0xFF && i < src.len() {
            if out >= dst.len() {
                return Err(CobsError::BufferTooSmall);
            }
            dst[out] = 0;
            out += 1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn enc(src: &[u8]) -> ([u8; 600], usize) {
        let mut out = [0u8; 600];
        let n = encode(src, &mut out).unwrap();
        (out, n)
    }

    #[test]
    fn wikipedia_examples() {
        let cases: &[(&[u8], &[u8])] = &[
            (&[0x00], &[0x01, 0x01]),
            (&[0x00, 0x00], &[0x01, 0x01, 0x01]),
            (&[0x00, 0x11, 0x00], &[0x01, 0x02, 0x11, 0x01]),
            (&[0x11, 0x22, 0x00, 0x33], &[0x03, 0x11, 0x22, 0x02, 0x33]),
            (&[0x11, 0x22, 0x33, 0x44], &[0x05, 0x11, 0x22, 0x33, 0x44]),
            (&[0x11, 0x00, 0x00, 0x00], &[0x02, 0x11, 0x01, 0x01, 0x01]),
            (&[], &[0x01]),
        ];
        for (raw, coded) in cases {
            let (out, n) = enc(raw);
            assert_eq!(&out[..n], *coded, "encode {raw:02x?}");
            let mut back = [0u8; 16];
            let m = decode(coded, &mut back).unwrap();
            assert_eq!(&back[..m], *raw, "decode {coded:02x?}");
        }
    }

    #[test]
    fn long_runs() {
        // 01..FE (254 non-zero bytes): one full block, no trailing empty block.
        let a: [u8; 254] = core::array::from_fn(|i| i as u8 + 1);
        let (out, n) = enc(&a);
        assert_eq!(n, 255);
        assert_eq!(out[0], 0xFF);
        // 01..FF (255 bytes): a full block, then a block of one.
        let b: [u8; 255] = core::array::from_fn(|i| i as u8 + 1);
        let (out, n) = enc(&b);
        assert_eq!(n, 257);
        assert_eq!((out[0], out[255], out[256]), (0xFF, 0x02, 0xFF));
        for raw in [&a[..], &b[..]] {
            let (out, n) = enc(raw);
            let mut back = [0u8; 300];
            let m = decode(&out[..n], &mut back).unwrap();
            assert_eq!(&back[..m], raw);
        }
    }

    #[test]
    fn rejects_malformed() {
        let mut out = [0u8; 8];
        assert_eq!(decode(&[0x05, 0x11], &mut out), Err(CobsError::Truncated));
        assert_eq!(decode(&[0x02, 0x00], &mut out), Err(CobsError::ZeroInFrame));
        assert_eq!(decode(&[0x00], &mut out), Err(CobsError::ZeroInFrame));
        assert_eq!(
            decode(&[0x09, 1, 2, 3, 4, 5, 6, 7, 8], &mut [0u8; 4]),
            Err(CobsError::BufferTooSmall)
        );
        assert_eq!(
            encode(&[1, 2, 3], &mut [0u8; 3]),
            Err(CobsError::BufferTooSmall)
        );
    }
}
