//! Reading input files with a size cap, so that `/dev/zero`, a FIFO or a stray multi-gigabyte
//! file given as a mesh fails at once with the file's name instead of filling memory.

use std::io::Read;
use std::path::Path;

use crate::error::SceneError;

/// The largest file of each kind that is read.
pub mod limits {
    /// OBJ meshes: far above any mesh the 128 MiB GPU buffers could hold.
    pub const OBJ: u64 = 1 << 30;
    pub const MTL: u64 = 64 << 20;
    /// Scene and settings files.
    pub const TOML: u64 = 16 << 20;
    /// Truth images: a 2048×2048 RGBA f32 EXR is 64 MiB uncompressed.
    pub const EXR: u64 = 1 << 30;
}

/// The bytes of a regular file of at most `limit` bytes; `kind` names it in errors.
pub fn read_capped(path: &Path, limit: u64, kind: &str) -> Result<Vec<u8>, SceneError> {
    let invalid = |message: String| SceneError::Parse {
        path: path.into(),
        message,
    };
    let meta = std::fs::metadata(path).map_err(|cause| SceneError::Io {
        path: path.into(),
        cause,
    })?;
    if meta.is_dir() {
        return Err(invalid(format!("is a directory, not {kind}")));
    }
    if !meta.is_file() {
        return Err(invalid(format!(
            "is not a regular file (a device or a pipe?), so it is not read as {kind}"
        )));
    }
    let too_big = |size: u64| {
        invalid(format!(
            "is {} MiB; {kind} larger than {} MiB is not read",
            size >> 20,
            limit >> 20
        ))
    };
    if meta.len() > limit {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(limit + 1).read_to_end(&mut bytes))
        .map_err(|cause| SceneError::Io {
            path: path.into(),
            cause,
        })?;
    if bytes.len() as u64 > limit {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// A capped text file: a UTF-8 byte-order mark is dropped, and bytes that are not UTF-8 (a
/// Latin-1 comment) become U+FFFD instead of rejecting the file, since every keyword is ASCII.
pub fn read_text(path: &Path, limit: u64, kind: &str) -> Result<String, SceneError> {
    let bytes = read_capped(path, limit, kind)?;
    let text = String::from_utf8_lossy(&bytes);
    Ok(text.strip_prefix('\u{feff}').unwrap_or(&text).to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_directories_and_large_files_are_refused() {
        let dir = std::env::temp_dir().join(format!("conetrace-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let err = |p: &Path, limit| {
            read_capped(p, limit, "an OBJ file")
                .unwrap_err()
                .to_string()
        };
        assert!(err(Path::new("/dev/zero"), 10).contains("not a regular file"));
        assert!(err(&dir, 10).contains("is a directory"));
        let big = dir.join("big.obj");
        std::fs::write(&big, vec![b'#'; 2 << 20]).unwrap();
        assert!(err(&big, 1 << 20).contains("is 2 MiB"));
        let bom = dir.join("bom.obj");
        std::fs::write(&bom, b"\xef\xbb\xbfv 0 0 0\n# caf\xe9\n").unwrap();
        assert_eq!(
            read_text(&bom, 100, "x").unwrap(),
            "v 0 0 0\n# caf\u{fffd}\n"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
