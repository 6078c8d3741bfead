//! Content hashes of the files a plan was made from, so that a report names exactly what
//! it was planned on and a later re-check can tell when a file changed.

use std::io::Read;
use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::PlanError;

/// A file and the SHA-256 of its bytes (lower-case hex).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileHash {
    /// The file as resolved when planning (absolute path, or `builtin:…`).
    pub path: String,
    /// SHA-256 of its contents, 64 lower-case hex digits.
    pub sha256: String,
}

/// SHA-256 of `bytes` as 64 lower-case hex digits.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// SHA-256 of a file's contents, read in blocks (a 10⁶-triangle mesh is not held twice).
pub fn sha256_file(path: &Path) -> Result<String, PlanError> {
    let io = |reason: String| PlanError::Io {
        path: path.display().to_string(),
        reason,
    };
    let mut file = std::fs::File::open(path).map_err(|e| io(e.to_string()))?;
    let mut hasher = Sha256::new();
    let mut block = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut block).map_err(|e| io(e.to_string()))?;
        if n == 0 {
            break;
        }
        hasher.update(&block[..n]);
    }
    Ok(hex(&hasher.finalize()))
}

fn hex(digest: &[u8]) -> String {
    use std::fmt::Write;
    digest.iter().fold(String::with_capacity(64), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// Checks that `expected` (when given) is a well-formed SHA-256 hex digest; `field` names
/// the scene field in the error.
pub(crate) fn check_digest_syntax(field: &str, expected: &str) -> Result<(), PlanError> {
    if expected.len() == 64 && expected.bytes().all(|b| b.is_ascii_hexdigit()) {
        Ok(())
    } else {
        Err(PlanError::InvalidScene {
            field: field.to_owned(),
            reason: format!("`{expected}` is not a SHA-256 digest (64 hex digits)"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_digests() {
        // FIPS 180-2 test vectors.
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn file_digest_equals_bytes_digest() {
        let dir = std::env::temp_dir().join(format!("grasp-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("big.bin");
        let bytes: Vec<u8> = (0..200_003u32).map(|i| (i * 7 % 251) as u8).collect();
        std::fs::write(&path, &bytes).unwrap();
        let from_file = sha256_file(&path);
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(from_file.unwrap(), sha256_hex(&bytes));
    }

    #[test]
    fn digest_syntax() {
        assert!(check_digest_syntax("f", &"a".repeat(64)).is_ok());
        assert!(check_digest_syntax("f", "abc").is_err());
        assert!(check_digest_syntax("f", &"g".repeat(64)).is_err());
    }
}
