//! A checksummed envelope for the binary files that a run saves and reads back: the
//! checkpoint of a run in progress and the entries of the packing cache.
//!
//! ```text
//! 8 bytes   the kind of file (b"INTRCKPT", b"INTRPACK")
//! 4 bytes   the envelope's format, little-endian (FORMAT)
//! 8 bytes   the payload's length in bytes, little-endian
//! 32 bytes  SHA-256 of the payload
//! payload   the saved state (postcard)
//! ```
//!
//! A file cut short, changed by a single bit, or of another kind is refused before its
//! payload is decoded, so a damaged file is told apart from one written by another version
//! of intruder, whose payload passes the checksum but does not decode.

use sha2::{Digest, Sha256};

/// The envelope's own format; a file of another format is refused as another version's.
pub const FORMAT: u32 = 1;

/// Length of the header before the payload.
const HEADER: usize = 8 + 4 + 8 + 32;

/// Why an envelope was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SealError {
    /// The file does not start with the kind's tag: another file, or one saved before
    /// envelopes existed.
    #[error("not a {kind} of intruder, or one saved by an older version")]
    NotOurs {
        /// What the file was expected to be.
        kind: &'static str,
    },
    /// The envelope is of another format: another version of intruder wrote it.
    #[error("a {kind} of another version of intruder (envelope format {found}, this version reads {FORMAT})")]
    OtherFormat {
        /// What the file was expected to be.
        kind: &'static str,
        /// The format it has.
        found: u32,
    },
    /// Fewer bytes than the header says: the file was cut short.
    #[error("truncated: {got} bytes of a {kind} of {expected}")]
    Truncated {
        /// What the file was expected to be.
        kind: &'static str,
        /// The file's length the header promises.
        expected: u64,
        /// Its length.
        got: u64,
    },
    /// The payload's checksum differs from the header's: the file is corrupt.
    #[error("corrupt: its SHA-256 checksum does not match its content")]
    Corrupt,
}

/// A kind of sealed file: its tag and its name in messages.
#[derive(Debug, Clone, Copy)]
pub struct Kind {
    /// The first 8 bytes of the file.
    pub tag: [u8; 8],
    /// What the file is, in messages.
    pub name: &'static str,
}

impl Kind {
    const fn new(tag: [u8; 8], name: &'static str) -> Kind {
        Kind { tag, name }
    }
}

/// The checkpoint of a run in progress (`checkpoint.bin`).
pub const CHECKPOINT: Kind = Kind::new(*b"INTRCKPT", "checkpoint");

/// The checkpoint of a contact-dynamics run in progress (`checkpoint-cd.bin`).
pub const CD_CHECKPOINT: Kind = Kind::new(*b"INTRCDCK", "contact-dynamics checkpoint");

/// An entry of the packing cache.
pub const PACKING: Kind = Kind::new(*b"INTRPACK", "packing-cache entry");

/// The contact network of one rest state, in the file of the networks a checkpoint points
/// into (`checkpoint-networks.bin`: one envelope per state, end to end).
pub const NETWORK: Kind = Kind::new(*b"INTRNETW", "contact network");

/// The payload in its envelope.
pub fn seal(kind: Kind, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(&kind.tag);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&Sha256::digest(payload));
    out.extend_from_slice(payload);
    out
}

/// `value` saved (postcard) in an envelope of `kind`.
pub fn seal_value(kind: Kind, value: &impl serde::Serialize) -> Vec<u8> {
    seal(
        kind,
        &postcard::to_stdvec(value).expect("a saved state always serialises"),
    )
}

/// The value saved in an envelope of `kind` ([`seal_value`]); refused with the envelope's
/// reason ([`SealError`]) when the file is damaged or another kind, and as one of another
/// version of intruder when its checked payload does not decode.
pub fn open_value<T: serde::de::DeserializeOwned>(kind: Kind, bytes: &[u8]) -> Result<T, String> {
    let payload = open(kind, bytes).map_err(|e| e.to_string())?;
    postcard::from_bytes(payload)
        .map_err(|e| format!("a {} of another version of intruder ({e})", kind.name))
}

/// The value saved in the file `path` as by [`open_value`]; `None` when there is no file to
/// read.
pub fn read_value<T: serde::de::DeserializeOwned>(
    kind: Kind,
    path: &std::path::Path,
) -> Result<Option<T>, String> {
    match std::fs::read(path) {
        Ok(bytes) => open_value(kind, &bytes).map(Some),
        Err(_) => Ok(None),
    }
}

/// The payload of an envelope of `kind`, once its length and checksum are verified.
pub fn open(kind: Kind, bytes: &[u8]) -> Result<&[u8], SealError> {
    open_first(kind, bytes).map(|(payload, _)| payload)
}

/// The payload of the envelope at the start of `bytes` (verified as by [`open`]) and the
/// bytes after it: envelopes laid end to end are read one after the other.
pub fn open_first(kind: Kind, bytes: &[u8]) -> Result<(&[u8], &[u8]), SealError> {
    if bytes.len() < 12 || bytes[..8] != kind.tag {
        return Err(SealError::NotOurs { kind: kind.name });
    }
    let format = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if format != FORMAT {
        return Err(SealError::OtherFormat {
            kind: kind.name,
            found: format,
        });
    }
    let truncated = |expected: u64| SealError::Truncated {
        kind: kind.name,
        expected,
        got: bytes.len() as u64,
    };
    if bytes.len() < HEADER {
        return Err(truncated(HEADER as u64));
    }
    let length = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let expected = (HEADER as u64).saturating_add(length);
    if (bytes.len() as u64) < expected {
        return Err(truncated(expected));
    }
    let payload = &bytes[HEADER..expected as usize];
    if Sha256::digest(payload).as_slice() != &bytes[20..HEADER] {
        return Err(SealError::Corrupt);
    }
    Ok((payload, &bytes[expected as usize..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sealed_payload_opens_to_itself() {
        let payload: Vec<u8> = (0..1000u32).map(|i| (i * 7 % 251) as u8).collect();
        let sealed = seal(CHECKPOINT, &payload);
        assert_eq!(open(CHECKPOINT, &sealed).unwrap(), payload.as_slice());
    }

    #[test]
    fn envelopes_end_to_end_open_one_after_the_other() {
        let mut file = seal(NETWORK, b"state 0");
        file.extend(seal(NETWORK, b""));
        file.extend(seal(NETWORK, b"state 2, longer"));
        let mut rest = &file[..];
        let mut got = Vec::new();
        while !rest.is_empty() {
            let (payload, after) = open_first(NETWORK, rest).unwrap();
            got.push(payload.to_vec());
            rest = after;
        }
        assert_eq!(
            got,
            [b"state 0".to_vec(), vec![], b"state 2, longer".to_vec()]
        );
        let cut = &file[..file.len() - 3];
        let (_, after) = open_first(NETWORK, cut).unwrap();
        let (_, after) = open_first(NETWORK, after).unwrap();
        assert!(matches!(
            open_first(NETWORK, after),
            Err(SealError::Truncated { .. })
        ));
    }

    #[test]
    fn every_single_bit_flip_in_the_payload_is_caught() {
        let payload = b"the engine's state at rest".to_vec();
        let sealed = seal(CHECKPOINT, &payload);
        for byte in HEADER..sealed.len() {
            for bit in 0..8 {
                let mut damaged = sealed.clone();
                damaged[byte] ^= 1 << bit;
                assert_eq!(open(CHECKPOINT, &damaged), Err(SealError::Corrupt));
            }
        }
    }

    #[test]
    fn a_cut_file_another_kind_and_another_format_are_told_apart() {
        let sealed = seal(PACKING, &[1, 2, 3, 4, 5]);
        let cut = &sealed[..sealed.len() - 2];
        assert_eq!(
            open(PACKING, cut),
            Err(SealError::Truncated {
                kind: "packing-cache entry",
                expected: sealed.len() as u64,
                got: cut.len() as u64
            })
        );
        assert!(matches!(
            open(CHECKPOINT, &sealed),
            Err(SealError::NotOurs { .. })
        ));
        assert!(matches!(
            open(PACKING, &sealed[..5]),
            Err(SealError::NotOurs { .. })
        ));
        let mut other = sealed.clone();
        other[8..12].copy_from_slice(&7u32.to_le_bytes());
        let err = open(PACKING, &other).unwrap_err();
        assert_eq!(
            err.to_string(),
            "a packing-cache entry of another version of intruder (envelope format 7, this \
             version reads 1)"
        );
    }
}
