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
use std::io::{Read, Seek, SeekFrom, Write};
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
            // 4: the memory buffer stores each s' once (a later row's s, or its own).
            Self::Checkpoint => 4,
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
    out.extend_from_slice(&header(kind, body.len() as u64, crc32fast::hash(&body)));
    out.extend_from_slice(&body);
    Ok(out)
}

/// CRC-32 of `value`'s encoding (the body a file of it would hold), streamed: an
/// identity for what a value is, wherever and whenever it was written.
pub fn digest<T: Serialize>(value: &T) -> Result<u32, String> {
    let mut out = std::io::BufWriter::with_capacity(
        STREAM_BUFFER,
        Summing {
            inner: std::io::sink(),
            crc: crc32fast::Hasher::new(),
            len: 0,
        },
    );
    bincode::serde::encode_into_std_write(value, &mut out, config()).map_err(|e| e.to_string())?;
    let summed = out.into_inner().map_err(|e| e.into_error().to_string())?;
    Ok(summed.crc.finalize())
}

/// Writes `value` to `path` atomically (temporary file, then rename), streaming the
/// body: a checkpoint holding a reward learner's memory buffer can be gigabytes, and
/// neither it nor a copy of it is built in memory.
pub fn write_file<T: Serialize>(path: &Path, kind: FileKind, value: &T) -> Result<(), CodecError> {
    let tmp = path.with_extension("tmp");
    let written = write_streamed(&tmp, kind, value).and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|source| CodecError::Io {
            path: path.into(),
            source,
        })
    });
    // On failure (a full disk, say) remove the temporary file: nothing half-written
    // is left beside the real one.
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Counts and checksums what passes through to the file.
struct Summing<W> {
    inner: W,
    crc: crc32fast::Hasher,
    len: u64,
}

impl<W: Write> Write for Summing<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.crc.update(&buf[..n]);
        self.len += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Header placeholder, the body through [`Summing`] (below the buffer, so it sees
/// large writes), then the real header over the placeholder.
fn write_streamed<T: Serialize>(path: &Path, kind: FileKind, value: &T) -> Result<(), CodecError> {
    let io = |source| CodecError::Io {
        path: path.into(),
        source,
    };
    let mut file = std::fs::File::create(path).map_err(io)?;
    file.write_all(&[0; HEADER_LEN]).map_err(io)?;
    let mut out = std::io::BufWriter::with_capacity(
        STREAM_BUFFER,
        Summing {
            inner: file,
            crc: crc32fast::Hasher::new(),
            len: 0,
        },
    );
    bincode::serde::encode_into_std_write(value, &mut out, config()).map_err(|e| match e {
        bincode::error::EncodeError::Io { inner, .. } => io(inner),
        e => CodecError::Body {
            path: path.into(),
            why: e.to_string(),
        },
    })?;
    let summed = out.into_inner().map_err(|e| io(e.into_error()))?;
    let mut file = summed.inner;
    file.seek(SeekFrom::Start(0)).map_err(io)?;
    file.write_all(&header(kind, summed.len, summed.crc.finalize()))
        .map_err(io)
}

/// Reads and checks a file of `kind` from `path`, streaming: the checksum is checked
/// in a first pass over the file, and only a body that passes is decoded, straight
/// from the file (no copy of a gigabyte checkpoint in memory beside what it holds).
pub fn read_file<T: DeserializeOwned>(path: &Path, kind: FileKind) -> Result<T, CodecError> {
    let io = |source| CodecError::Io {
        path: path.into(),
        source,
    };
    let mut file = std::fs::File::open(path).map_err(io)?;
    let file_len = file.metadata().map_err(io)?.len();
    // A file shorter than the header gets check_header's refusal of a short one.
    let mut head = [0u8; HEADER_LEN];
    let head_len = file_len.min(HEADER_LEN as u64) as usize;
    file.read_exact(&mut head[..head_len]).map_err(io)?;
    let (len, crc) = check_header(path, kind, &head[..head_len])?;
    if file_len - HEADER_LEN as u64 != len {
        return Err(CodecError::Checksum { path: path.into() });
    }
    let mut hasher = crc32fast::Hasher::new();
    let mut buf = vec![0u8; STREAM_BUFFER];
    loop {
        let n = file.read(&mut buf).map_err(io)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    if hasher.finalize() != crc {
        return Err(CodecError::Checksum { path: path.into() });
    }
    file.seek(SeekFrom::Start(HEADER_LEN as u64)).map_err(io)?;
    let mut body = std::io::BufReader::with_capacity(STREAM_BUFFER, file.take(len));
    bincode::serde::decode_from_std_read(&mut body, config()).map_err(|e| CodecError::Body {
        path: path.into(),
        why: e.to_string(),
    })
}

/// Bytes per read or write of a streamed file.
const STREAM_BUFFER: usize = 1 << 20;

/// The header of a body of `len` bytes with checksum `crc`.
fn header(kind: FileKind, len: u64, crc: u32) -> [u8; HEADER_LEN] {
    let mut h = [0u8; HEADER_LEN];
    h[0..4].copy_from_slice(MAGIC);
    h[4..8].copy_from_slice(&kind.tag());
    h[8..12].copy_from_slice(&kind.version().to_le_bytes());
    h[12..20].copy_from_slice(&len.to_le_bytes());
    h[20..24].copy_from_slice(&crc.to_le_bytes());
    h
}

/// Checks magic, kind and version of a header; its body length and checksum.
fn check_header(path: &Path, kind: FileKind, head: &[u8]) -> Result<(u64, u32), CodecError> {
    let bad = |why: &str| CodecError::BadHeader {
        path: path.into(),
        expected: kind,
        why: why.into(),
    };
    if head.len() < HEADER_LEN {
        return Err(bad("shorter than the header"));
    }
    if &head[0..4] != MAGIC {
        return Err(bad("wrong magic"));
    }
    if head[4..8] != kind.tag() {
        return Err(bad(&format!(
            "it is a {:?} file",
            String::from_utf8_lossy(&head[4..8])
        )));
    }
    let u32_at = |o: usize| u32::from_le_bytes([head[o], head[o + 1], head[o + 2], head[o + 3]]);
    let version = u32_at(8);
    if version != kind.version() {
        return Err(CodecError::Version {
            path: path.into(),
            found: version,
            supported: kind.version(),
        });
    }
    let mut len_bytes = [0u8; 8];
    len_bytes.copy_from_slice(&head[12..20]);
    Ok((u64::from_le_bytes(len_bytes), u32_at(20)))
}

/// Checks and decodes bytes of `kind`; `path` only labels errors.
pub fn decode<T: DeserializeOwned>(
    path: &Path,
    kind: FileKind,
    bytes: &[u8],
) -> Result<T, CodecError> {
    let (len, crc) = check_header(path, kind, bytes)?;
    let body = &bytes[HEADER_LEN..];
    if body.len() as u64 != len || crc32fast::hash(body) != crc {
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

    #[test]
    fn digest_is_the_checksum_of_the_body_and_tells_values_apart() {
        let t = Thing {
            name: "hopper".into(),
            xs: vec![1.0, -2.5, 3.25],
        };
        let bytes = encode(FileKind::Policy, &t).expect("encode");
        let (_, crc) = check_header(Path::new("mem"), FileKind::Policy, &bytes).expect("header");
        assert_eq!(digest(&t), Ok(crc));
        let other = Thing {
            xs: vec![1.0, -2.5, 3.2500002],
            ..t
        };
        assert_ne!(digest(&other), Ok(crc));
    }

    #[test]
    fn streamed_files_hold_the_bytes_of_encode_and_refuse_damage() {
        let dir = std::env::temp_dir().join(format!("darl-codec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("thing.bin");
        // Larger than the stream buffer, so that the body crosses several writes.
        let t = Thing {
            name: "humanoid".into(),
            xs: (0..700_000).map(|i| i as f32 * 0.5 - 3.0).collect(),
        };
        write_file(&path, FileKind::Checkpoint, &t).expect("write");
        let bytes = std::fs::read(&path).expect("read");
        assert_eq!(bytes, encode(FileKind::Checkpoint, &t).expect("encode"));
        assert!(!path.with_extension("tmp").exists());
        let back: Thing = read_file(&path, FileKind::Checkpoint).expect("read back");
        assert_eq!(back, t);
        let damaged = |edit: &dyn Fn(&mut Vec<u8>)| {
            let mut b = bytes.clone();
            edit(&mut b);
            std::fs::write(&path, b).expect("write damaged");
            read_file::<Thing>(&path, FileKind::Checkpoint)
        };
        assert!(matches!(
            damaged(&|b| b[2_000_000] ^= 4),
            Err(CodecError::Checksum { .. })
        ));
        assert!(matches!(
            damaged(&|b| b.truncate(b.len() - 1)),
            Err(CodecError::Checksum { .. })
        ));
        assert!(matches!(
            damaged(&|b| b.truncate(10)),
            Err(CodecError::BadHeader { .. })
        ));
        assert!(matches!(
            damaged(&|b| b[8] = 9),
            Err(CodecError::Version { found: 9, .. })
        ));
        assert!(matches!(
            read_file::<Thing>(&dir.join("missing.bin"), FileKind::Checkpoint),
            Err(CodecError::Io { .. })
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
