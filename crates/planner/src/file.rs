//! The model file container: a fixed preamble, a bincode header and a bincode body, both
//! covered by a SHA-256 checksum.
//!
//! ```text
//! offset  size  field
//! 0       8     magic  b"TOMPMDL\0"
//! 8       4     format version, u32 little endian (FORMAT_VERSION)
//! 12      8     header length H, u64 little endian
//! 20      8     body length B, u64 little endian
//! 28      32    SHA-256 of header bytes ++ body bytes
//! 60      H     header: bincode 2 (serde, standard config) of ModelHeader
//! 60+H    B     body:   bincode 2 (serde, standard config) of the trained model
//! ```
//!
//! The header is readable on its own (`read_header`) so that a tool can tell which robot and
//! scenario a file belongs to without decoding the body. Every length is checked against the
//! file size before anything is allocated, and the checksum is checked before anything is
//! decoded, so a truncated or corrupted file is a [`FileError`], never a panic or a huge
//! allocation.

use serde::{Deserialize, Serialize, de::DeserializeOwned};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The first eight bytes of every model file.
pub const MAGIC: [u8; 8] = *b"TOMPMDL\0";
/// The container and body layout version this build writes and reads. Version 3 (this build):
/// the body holds each input's range tolerance (`TrainedModel::input_tolerance`) and the GP's
/// inputs left out as constants; version 2 added the optional weight compression basis
/// (`TrainedModel::output_basis`). Older files are refused with [`FileError::Version`]
/// (retrain).
pub const FORMAT_VERSION: u32 = 3;
const PREAMBLE: usize = 8 + 4 + 8 + 8 + 32;

/// What a model file says about itself, readable without decoding the body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelHeader {
    /// Version of tomp that wrote the file (crate version).
    pub writer: String,
    /// Robot name from the URDF.
    pub robot_name: String,
    /// Lower-case hex SHA-256 of the URDF text the model was trained for.
    pub urdf_sha256: String,
    /// Scenario name the training data came from.
    pub scenario: String,
    /// Number of joints (nv).
    pub dof: usize,
    /// Number of training queries.
    pub training_queries: usize,
}

/// Errors reading or writing a model file. Each names the file.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The operating system refused. The OS error is in the message and is not repeated as a
    /// source, so that a chain of errors prints it once.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
    /// The file is not a tomp model at all.
    #[error("{path}: not a tomp model file (bad magic bytes {found:02x?})")]
    BadMagic {
        /// The file.
        path: PathBuf,
        /// The first bytes found.
        found: Vec<u8>,
    },
    /// The file was written by another format version.
    #[error(
        "{path}: model format version {found}, this build reads version {expected}; retrain or use a matching tomp"
    )]
    Version {
        /// The file.
        path: PathBuf,
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        expected: u32,
    },
    /// The file is shorter than its lengths say.
    #[error("{path}: truncated: {needed} bytes expected, {found} present")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Bytes the preamble announces.
        needed: u64,
        /// Bytes present.
        found: u64,
    },
    /// The contents do not match the checksum.
    #[error("{path}: corrupted: SHA-256 of the contents does not match the stored checksum")]
    Checksum {
        /// The file.
        path: PathBuf,
    },
    /// Header or body did not decode (or encode).
    #[error("{path}: cannot (de)serialize the {part}: {message}")]
    Codec {
        /// The file.
        path: PathBuf,
        /// `header` or `body`.
        part: &'static str,
        /// The codec's message.
        message: String,
    },
}

fn config() -> bincode::config::Configuration {
    bincode::config::standard()
}

fn encode<T: Serialize>(path: &Path, part: &'static str, v: &T) -> Result<Vec<u8>, FileError> {
    bincode::serde::encode_to_vec(v, config()).map_err(|e| FileError::Codec {
        path: path.to_path_buf(),
        part,
        message: e.to_string(),
    })
}

fn decode<T: DeserializeOwned>(path: &Path, part: &'static str, b: &[u8]) -> Result<T, FileError> {
    let codec = |message: String| FileError::Codec {
        path: path.to_path_buf(),
        part,
        message,
    };
    let (v, used) =
        bincode::serde::decode_from_slice(b, config()).map_err(|e| codec(e.to_string()))?;
    if used != b.len() {
        return Err(codec(format!("{} trailing bytes", b.len() - used)));
    }
    Ok(v)
}

/// Encodes header and body into the container bytes.
pub fn to_bytes<B: Serialize>(
    path: &Path,
    header: &ModelHeader,
    body: &B,
) -> Result<Vec<u8>, FileError> {
    let h = encode(path, "header", header)?;
    let b = encode(path, "body", body)?;
    let mut hasher = Sha256::new();
    hasher.update(&h);
    hasher.update(&b);
    let sum = hasher.finalize();
    let mut out = Vec::with_capacity(PREAMBLE + h.len() + b.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(h.len() as u64).to_le_bytes());
    out.extend_from_slice(&(b.len() as u64).to_le_bytes());
    out.extend_from_slice(&sum);
    out.extend_from_slice(&h);
    out.extend_from_slice(&b);
    Ok(out)
}

/// Writes a model file atomically (temporary file, then rename).
pub fn write<B: Serialize>(path: &Path, header: &ModelHeader, body: &B) -> Result<(), FileError> {
    let bytes = to_bytes(path, header, body)?;
    let io = |cause| FileError::Io {
        path: path.to_path_buf(),
        cause,
    };
    let tmp = path.with_extension("tmp-write");
    std::fs::write(&tmp, &bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

struct Parts<'a> {
    header: &'a [u8],
    body: &'a [u8],
}

fn split<'a>(path: &Path, bytes: &'a [u8], verify: bool) -> Result<Parts<'a>, FileError> {
    let p = || path.to_path_buf();
    if bytes.len() < 8 || bytes[..8] != MAGIC {
        return Err(FileError::BadMagic {
            path: p(),
            found: bytes[..bytes.len().min(8)].to_vec(),
        });
    }
    if bytes.len() < PREAMBLE {
        return Err(FileError::Truncated {
            path: p(),
            needed: PREAMBLE as u64,
            found: bytes.len() as u64,
        });
    }
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes"));
    let u64_at = |o: usize| u64::from_le_bytes(bytes[o..o + 8].try_into().expect("8 bytes"));
    let version = u32_at(8);
    if version != FORMAT_VERSION {
        return Err(FileError::Version {
            path: p(),
            found: version,
            expected: FORMAT_VERSION,
        });
    }
    let (hl, bl) = (u64_at(12), u64_at(20));
    let needed = (PREAMBLE as u64).saturating_add(hl).saturating_add(bl);
    if needed != bytes.len() as u64 {
        return Err(FileError::Truncated {
            path: p(),
            needed,
            found: bytes.len() as u64,
        });
    }
    let (hl, bl) = (hl as usize, bl as usize);
    let header = &bytes[PREAMBLE..PREAMBLE + hl];
    let body = &bytes[PREAMBLE + hl..PREAMBLE + hl + bl];
    if verify {
        let mut hasher = Sha256::new();
        hasher.update(header);
        hasher.update(body);
        if hasher.finalize().as_slice() != &bytes[28..60] {
            return Err(FileError::Checksum { path: p() });
        }
    }
    Ok(Parts { header, body })
}

/// Decodes container bytes (checksum verified) into header and body.
pub fn from_bytes<B: DeserializeOwned>(
    path: &Path,
    bytes: &[u8],
) -> Result<(ModelHeader, B), FileError> {
    let parts = split(path, bytes, true)?;
    Ok((
        decode(path, "header", parts.header)?,
        decode(path, "body", parts.body)?,
    ))
}

/// Reads and verifies a whole model file.
pub fn read<B: DeserializeOwned>(path: &Path) -> Result<(ModelHeader, B), FileError> {
    let bytes = std::fs::read(path).map_err(|cause| FileError::Io {
        path: path.to_path_buf(),
        cause,
    })?;
    from_bytes(path, &bytes)
}

/// Reads only the header (no checksum over the body: a quick look, not a validation).
pub fn read_header(path: &Path) -> Result<ModelHeader, FileError> {
    let bytes = std::fs::read(path).map_err(|cause| FileError::Io {
        path: path.to_path_buf(),
        cause,
    })?;
    let parts = split(path, &bytes, false)?;
    decode(path, "header", parts.header)
}

/// Lower-case hex SHA-256 of a text (used for the URDF fingerprint).
pub fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Body {
        w: Vec<f64>,
        name: String,
    }

    fn sample() -> (ModelHeader, Body) {
        let h = ModelHeader {
            writer: "test".into(),
            robot_name: "arm".into(),
            urdf_sha256: sha256_hex("<robot/>"),
            scenario: "s".into(),
            dof: 6,
            training_queries: 3,
        };
        let b = Body {
            w: vec![0.1, -3.5e-300, f64::MAX, 1.0 / 3.0],
            name: "x".into(),
        };
        (h, b)
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let (h, b) = sample();
        let p = Path::new("m.tomp");
        let bytes = to_bytes(p, &h, &b).unwrap();
        let (h2, b2): (ModelHeader, Body) = from_bytes(p, &bytes).unwrap();
        assert_eq!(h, h2);
        assert_eq!(
            b.w.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            b2.w.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(to_bytes(p, &h2, &b2).unwrap(), bytes);
    }

    #[test]
    fn every_truncation_and_every_flipped_byte_is_an_error() {
        let (h, b) = sample();
        let p = Path::new("m.tomp");
        let bytes = to_bytes(p, &h, &b).unwrap();
        for n in 0..bytes.len() {
            assert!(
                from_bytes::<Body>(p, &bytes[..n]).is_err(),
                "truncated at {n} accepted"
            );
        }
        for i in 0..bytes.len() {
            let mut c = bytes.clone();
            c[i] ^= 0x5a;
            assert!(
                from_bytes::<Body>(p, &c).is_err(),
                "flipped byte {i} accepted"
            );
        }
    }

    #[test]
    fn errors_name_the_problem() {
        let (h, b) = sample();
        let p = Path::new("m.tomp");
        let mut bytes = to_bytes(p, &h, &b).unwrap();
        assert!(matches!(
            from_bytes::<Body>(p, b"PK\x03\x04zipzipzip"),
            Err(FileError::BadMagic { .. })
        ));
        let n = bytes.len();
        assert!(matches!(
            from_bytes::<Body>(p, &bytes[..n - 1]),
            Err(FileError::Truncated { .. })
        ));
        bytes[n - 1] ^= 1;
        assert!(matches!(
            from_bytes::<Body>(p, &bytes),
            Err(FileError::Checksum { .. })
        ));
        bytes[n - 1] ^= 1;
        bytes[8] = 99;
        let e = from_bytes::<Body>(p, &bytes).unwrap_err();
        assert!(matches!(e, FileError::Version { found: 99, .. }));
        assert!(e.to_string().contains("m.tomp"));
    }
}
