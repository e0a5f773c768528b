//! The one file codec: a fixed header (magic, kind, format version, body length,
//! CRC-32 of the body) followed by a bincode 2 (serde) body.
//!
//! ```text
//! offset  size  field
//! 0       4     magic  b"DARL"
//! 4       4     kind   e.g. b"POLI"
//! 8       4     format version (u32 LE)
//! 12      8     body length (u64 LE)
//! 20      4     CRC-32 of the body (u32 LE)
//! 24      ...   body
//! ```

use serde::{Serialize, de::DeserializeOwned};
use std::path::{Path, PathBuf};
use thiserror::Error;

const MAGIC: &[u8; 4] = b"DARL";
const HEADER_LEN: usize = 24;

/// What a file holds; each kind has its own format version.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A policy with its observation normalizer.
    Policy,
    /// Expert demonstrations.
    Demos,
    /// A learner checkpoint.
    Checkpoint,
    /// A frozen reward ensemble.
    Ensemble,
}

impl FileKind {
    fn tag(self) -> [u8; 4] {
        *match self {
            Self::Policy => b"POLI",
            Self::Demos => b"DEMO",
            Self::Checkpoint => b"CKPT",
            Self::Ensemble => b"ENSM",
        }
    }

    /// Current format version of this kind.
    pub fn version(self) -> u32 {
        match self {
            // 2: learner checkpoints carry the episodes in progress.
            // 3: ensemble members in it carry their snapshot's anchors.
            Self::Checkpoint => 3,
            // 2: members carry mean logits and memory-buffer means (anchors), the
            // normalized form its space and learner data.
            Self::Ensemble => 2,
            _ => 1,
        }
    }
}

/// Why a file could not be written or read.
#[derive(Debug, Error)]
pub enum CodecError {
    /// Filesystem error.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// Not a DARL file, or a different kind, or too short.
    #[error("{path}: not a DARL {expected:?} file ({why})")]
    BadHeader {
        /// The file.
        path: PathBuf,
        /// The kind asked for.
        expected: FileKind,
        /// What was wrong.
        why: String,
    },
    /// Written by a different format version.
    #[error("{path}: format version {found}, this build reads version {supported}")]
    Version {
        /// The file.
        path: PathBuf,
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// The body does not match its checksum (truncated or corrupted).
    #[error("{path}: checksum mismatch (file truncated or corrupted)")]
    Checksum {
        /// The file.
        path: PathBuf,
    },
    /// The body could not be encoded or decoded.
    #[error("{path}: {why}")]
    Body {
        /// The file.
        path: PathBuf,
        /// What bincode said.
        why: String,
    },
}

fn config() -> bincode::config::Configuration {
    bincode::config::standard()
}

/// Encodes `value` with a header for `kind` (no file involved).
pub fn encode<T: Serialize>(kind: FileKind, value: &T) -> Result<Vec<u8>, String> {
    let body = bincode::serde::encode_to_vec(value, config()).map_err(|e| e.to_string())?;
    let mut out = Vec::with_capacity(HEADER_LEN + body.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&kind.tag());
    out.extend_from_slice(&kind.version().to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&body).to_le_bytes());
    out.extend_from_slice(&body);
    Ok(out)
}

/// Writes `value` to `path` atomically (temporary file, then rename).
pub fn write_file<T: Serialize>(path: &Path, kind: FileKind, value: &T) -> Result<(), CodecError> {
    let bytes = encode(kind, value).map_err(|why| CodecError::Body {
        path: path.into(),
        why,
    })?;
    let tmp = path.with_extension("tmp");
    let io = |source| CodecError::Io {
        path: path.into(),
        source,
    };
    // On failure (a full disk, say) remove the temporary file: nothing half-written
    // is left beside the real one.
    let written = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written.map_err(io)
}

/// Reads and checks a file of `kind` from `path`.
pub fn read_file<T: DeserializeOwned>(path: &Path, kind: FileKind) -> Result<T, CodecError> {
    let bytes = std::fs::read(path).map_err(|source| CodecError::Io {
        path: path.into(),
        source,
    })?;
    decode(path, kind, &bytes)
}

/// Checks and decodes bytes of `kind`; `path` only labels errors.
pub fn decode<T: DeserializeOwned>(
    path: &Path,
    kind: FileKind,
    bytes: &[u8],
) -> Result<T, CodecError> {
    let bad = |why: &str| CodecError::BadHeader {
        path: path.into(),
        expected: kind,
        why: why.into(),
    };
    if bytes.len() < HEADER_LEN {
        return Err(bad("shorter than the header"));
    }
    if &bytes[0..4] != MAGIC {
        return Err(bad("wrong magic"));
    }
    if bytes[4..8] != kind.tag() {
        return Err(bad(&format!(
            "it is a {:?} file",
            String::from_utf8_lossy(&bytes[4..8])
        )));
    }
    let u32_at =
        |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let version = u32_at(8);
    if version != kind.version() {
        return Err(CodecError::Version {
            path: path.into(),
            found: version,
            supported: kind.version(),
        });
    }
    let mut len_bytes = [0u8; 8];
    len_bytes.copy_from_slice(&bytes[12..20]);
    let len = u64::from_le_bytes(len_bytes) as usize;
    let body = &bytes[HEADER_LEN..];
    if body.len() != len || crc32fast::hash(body) != u32_at(20) {
        return Err(CodecError::Checksum { path: path.into() });
    }
    let (value, _) =
        bincode::serde::decode_from_slice(body, config()).map_err(|e| CodecError::Body {
            path: path.into(),
            why: e.to_string(),
        })?;
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
    struct Thing {
        name: String,
        xs: Vec<f32>,
    }

    #[test]
    fn round_trips_and_refuses_damage() {
        let t = Thing {
            name: "hopper".into(),
            xs: vec![1.0, -2.5, 3.25],
        };
        let p = Path::new("mem");
        let bytes = encode(FileKind::Policy, &t).expect("encode");
        let back: Thing = decode(p, FileKind::Policy, &bytes).expect("decode");
        assert_eq!(back, t);
        assert!(matches!(
            decode::<Thing>(p, FileKind::Demos, &bytes),
            Err(CodecError::BadHeader { .. })
        ));
        let mut flipped = bytes.clone();
        *flipped.last_mut().expect("non-empty") ^= 1;
        assert!(matches!(
            decode::<Thing>(p, FileKind::Policy, &flipped),
            Err(CodecError::Checksum { .. })
        ));
        assert!(matches!(
            decode::<Thing>(p, FileKind::Policy, &bytes[..bytes.len() - 2]),
            Err(CodecError::Checksum { .. })
        ));
        let mut v2 = bytes.clone();
        v2[8] = 2;
        assert!(matches!(
            decode::<Thing>(p, FileKind::Policy, &v2),
            Err(CodecError::Version { found: 2, .. })
        ));
        assert!(matches!(
            decode::<Thing>(p, FileKind::Policy, b"nope"),
            Err(CodecError::BadHeader { .. })
        ));
    }
}
