//! The checkpoint container: a 32-byte header, then the payload.
//!
//! | bytes  | content                                            |
//! |--------|----------------------------------------------------|
//! | 0..8   | magic `CFDDEMCK`                                   |
//! | 8..12  | format version, u32 little-endian                  |
//! | 12..16 | reserved, zero                                     |
//! | 16..24 | payload length in bytes, u64 little-endian         |
//! | 24..32 | FNV-1a 64 of the payload, u64 little-endian        |
//! | 32..   | payload: [`super::state::Checkpoint`] as postcard  |
//!
//! The length and the checksum tell a truncated or damaged file from a good one before any of it is
//! decoded (postcard alone would accept a flipped bit in an f64).

use super::CheckpointError;
use std::io::Write;
use std::path::Path;

pub const MAGIC: &[u8; 8] = b"CFDDEMCK";
/// Bump on any change of the payload's layout: old files are then refused by name, not misread.
pub const FORMAT_VERSION: u32 = 5;
const HEADER: usize = 32;

/// FNV-1a, 64 bit: enough to catch damage and changed cases, and needs no dependency.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

pub fn encode(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a64(payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// The payload of a checkpoint file's bytes, after checking magic, version, length and checksum.
pub fn decode<'a>(path: &Path, bytes: &'a [u8]) -> Result<&'a [u8], CheckpointError> {
    let damaged = |why: String| CheckpointError::Damaged {
        path: path.to_path_buf(),
        why,
    };
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err(damaged(format!(
            "not a cfddem checkpoint: {} bytes without the CFDDEMCK header",
            bytes.len()
        )));
    }
    let word = |a: usize| u64::from_le_bytes(bytes[a..a + 8].try_into().expect("8 bytes"));
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(CheckpointError::Version {
            path: path.to_path_buf(),
            found: version,
            expected: FORMAT_VERSION,
        });
    }
    let len = word(16);
    let have = (bytes.len() - HEADER) as u64;
    if have != len {
        return Err(damaged(format!(
            "{} of {len} payload bytes{}",
            have,
            if have < len { ": truncated" } else { "" }
        )));
    }
    let payload = &bytes[HEADER..];
    if fnv1a64(payload) != word(24) {
        return Err(damaged("checksum mismatch".into()));
    }
    Ok(payload)
}

/// Writes `bytes` so that `path` holds either its old content or all of the new one, also after
/// a crash or power loss: a temporary file in the same folder, fsync, rename, fsync of the folder.
pub fn write_durable(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| std::io::Error::other("the checkpoint path has no file name"))?;
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    if let Some(dir) = path.parent() {
        // The rename itself is durable only once the folder's entry is on disk.
        if let Ok(d) = std::fs::File::open(if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        }) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_damage() {
        let p = Path::new("x.ckpt");
        let bytes = encode(b"hello checkpoint");
        assert_eq!(decode(p, &bytes).unwrap(), b"hello checkpoint");
        let err = decode(p, &bytes[..bytes.len() - 3]).unwrap_err().to_string();
        assert!(err.contains("truncated"), "{err}");
        let mut flipped = bytes.clone();
        *flipped.last_mut().unwrap() ^= 1;
        assert!(decode(p, &flipped).unwrap_err().to_string().contains("checksum"));
        assert!(decode(p, b"garbage")
            .unwrap_err()
            .to_string()
            .contains("not a cfddem checkpoint"));
        let mut v2 = bytes;
        v2[8] = 9;
        assert!(decode(p, &v2).unwrap_err().to_string().contains("format version 9"));
    }
}
