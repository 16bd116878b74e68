//! CRC-32/ISO-HDLC, the checksum of every frame.
//!
//! The zlib/Ethernet CRC (reflected polynomial `0xEDB88320`, initial value and final XOR
//! `0xFFFF_FFFF`; check value `0xCBF43926` for `"123456789"`). Why 32 bits and not the usual
//! 16 of small serial protocols: a 16-bit CRC lets one random corrupted frame in 65 536
//! through, which a pressure regulator should not act on and which a property test over
//! random corruption would eventually hit; 32 bits make that 1 in 4·10⁹, and guarantee
//! the detection of every 1-, 2- and 3-bit error and every burst of up to 32 bits in
//! frames of our size. It is computed bit by bit on both sides: 70 bytes at most per frame
//! cost the Arduino well under a millisecond, and no 1 KiB table in its 2 KiB of RAM.

/// The CRC of `data`.
///
/// ```
/// assert_eq!(ancf_hw::crc::crc32(b"123456789"), 0xCBF4_3926);
/// ```
pub const fn crc32(data: &[u8]) -> u32 {
    !update(0xFFFF_FFFF, data)
}

/// Feeds `data` into a running (not yet inverted) CRC register.
pub const fn update(mut crc: u32, data: &[u8]) -> u32 {
    let mut i = 0;
    while i < data.len() {
        crc ^= data[i] as u32;
        let mut bit = 0;
        while bit < 8 {
            // Branch-free form of "shift, and XOR the polynomial if a 1 fell out".
            crc = (crc >> 1) ^ (0xEDB8_8320 & (crc & 1).wrapping_neg());
            bit += 1;
        }
        i += 1;
    }
    crc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_values() {
        assert_eq!(crc32(b""), 0);
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        // Incremental use gives the same as one pass.
        let r = update(update(0xFFFF_FFFF, b"1234"), b"56789");
        assert_eq!(!r, 0xCBF4_3926);
    }
}
