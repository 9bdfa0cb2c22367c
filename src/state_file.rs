//! The state file's container: a magic header, the format version, the payload's length, the
//! payload (the filter's snapshot in postcard, [`crate::filter::SlamFilter::save_state`]) and a
//! CRC-32 of the payload. Reading it tells a file that is not a state file, one of another
//! format version, a truncated one and a corrupted one apart, each with its own message.
//!
//! Layout (little-endian): `MAGIC` (8 bytes) · version (u32) · payload length n (u64) ·
//! payload (n bytes) · CRC-32 of the payload (u32).

use crate::error::SlamError;

/// The first eight bytes of every state file.
pub const MAGIC: [u8; 8] = *b"FSLAMST\x1a";
/// The version of the payload's layout this build writes and reads. Any change to what the
/// snapshot holds, or to how it is encoded, takes a new version.
pub const FORMAT_VERSION: u32 = 1;
const HEADER_LEN: usize = 8 + 4 + 8;
const CHECKSUM_LEN: usize = 4;

/// `payload` in the container.
pub fn wrap(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len() + CHECKSUM_LEN);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    out.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
    out
}

/// The payload of a container, checked: the header, the version, the length and the checksum.
pub fn unwrap(bytes: &[u8]) -> Result<&[u8], SlamError> {
    let n = bytes.len();
    if n < MAGIC.len() {
        return Err(if MAGIC.starts_with(bytes) && n > 0 {
            truncated(n, HEADER_LEN)
        } else {
            not_a_state_file(n)
        });
    }
    if bytes[..MAGIC.len()] != MAGIC {
        return Err(not_a_state_file(n));
    }
    if n < HEADER_LEN {
        return Err(truncated(n, HEADER_LEN));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(SlamError::state(format!(
            "the state file has format version {version}; this fusion-slam reads version \
             {FORMAT_VERSION} only: load it with the fusion-slam that wrote it, or map the log \
             again"
        )));
    }
    let length = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let expected = (HEADER_LEN as u64)
        .saturating_add(length)
        .saturating_add(CHECKSUM_LEN as u64);
    if (n as u64) < expected {
        return Err(truncated(n, expected as usize));
    }
    if (n as u64) > expected {
        return Err(SlamError::state(format!(
            "the state file has {} bytes after its end ({n} bytes, the header says {expected}): \
             it is corrupted or two files were joined",
            n as u64 - expected
        )));
    }
    let payload = &bytes[HEADER_LEN..n - CHECKSUM_LEN];
    let stored = u32::from_le_bytes(bytes[n - CHECKSUM_LEN..].try_into().expect("4 bytes"));
    if crc32fast::hash(payload) != stored {
        return Err(SlamError::state(
            "the state file is corrupted: its checksum does not match its contents",
        ));
    }
    Ok(payload)
}

fn not_a_state_file(n: usize) -> SlamError {
    SlamError::state(format!(
        "not a fusion-slam state file ({n} bytes that do not start with its header); state \
         files are written by FusionSlam.save or `fusion-slam run --save`"
    ))
}

fn truncated(n: usize, expected: usize) -> SlamError {
    SlamError::state(format!(
        "the state file is truncated: {n} bytes, where the header says {expected} (was it \
         copied or written completely?)"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(bytes: &[u8]) -> String {
        unwrap(bytes).unwrap_err().to_string()
    }

    #[test]
    fn a_wrapped_payload_comes_back() {
        let data = b"some payload".to_vec();
        assert_eq!(unwrap(&wrap(&data)).unwrap(), &data[..]);
        assert_eq!(unwrap(&wrap(&[])).unwrap(), &[] as &[u8]);
    }

    #[test]
    fn each_damage_has_its_own_message() {
        let good = wrap(b"0123456789abcdef");
        for cut in [3, 8, 15, 20, good.len() - 1] {
            assert!(message(&good[..cut]).contains("truncated"), "cut {cut}");
        }
        assert!(message(b"").contains("not a fusion-slam state file"));
        assert!(message(b"PNG\x89 not it at all").contains("not a fusion-slam state file"));
        let mut flipped = good.clone();
        flipped[HEADER_LEN + 3] ^= 0x10;
        assert!(message(&flipped).contains("checksum"));
        let mut other = good.clone();
        other[8] = 2;
        assert!(message(&other).contains("format version 2"));
        let mut longer = good.clone();
        longer.push(0);
        assert!(message(&longer).contains("after its end"));
    }
}
