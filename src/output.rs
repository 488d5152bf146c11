//! Output files: checked before any work, written through a temporary file and a rename, so a
//! failed or interrupted run never costs the user an existing file.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// The nearest ancestor of `path` that exists (`.` for a relative path with none).
fn existing_ancestor(path: &Path) -> PathBuf {
    let mut dir = path.parent();
    while let Some(d) = dir {
        if d.as_os_str().is_empty() {
            break;
        }
        if d.exists() {
            return d.to_path_buf();
        }
        dir = d.parent();
    }
    PathBuf::from(".")
}

/// Checks that folders can be created under `ancestor` by creating and removing a probe.
fn check_writable(ancestor: &Path, flag: &str, path: &Path) -> Result<()> {
    if !ancestor.is_dir() {
        bail!(
            "{flag} {}: {} is not a folder",
            path.display(),
            ancestor.display()
        );
    }
    let probe = ancestor.join(format!(".conetrace-probe-{}", std::process::id()));
    std::fs::write(&probe, b"").with_context(|| {
        format!(
            "{flag} {}: cannot write in {}",
            path.display(),
            ancestor.display()
        )
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Checks, before any work, that `path` can be written as a file with one of `extensions`
/// (lower case, without the dot); `flag` names the option in errors.
pub fn check_file(path: &Path, extensions: &[&str], flag: &str) -> Result<()> {
    let wanted = extensions
        .iter()
        .map(|e| format!(".{e}"))
        .collect::<Vec<_>>()
        .join(" or ");
    if path.is_dir() {
        bail!(
            "{flag} {}: is a folder; give a file name ending in {wanted}",
            path.display()
        );
    }
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    if !extensions.contains(&ext.as_str()) {
        bail!(
            "{flag} {}: conetrace writes {wanted} files here, not `{}`",
            path.display(),
            if ext.is_empty() {
                "(no extension)".into()
            } else {
                format!(".{ext}")
            }
        );
    }
    check_writable(&existing_ancestor(path), flag, path)
}

/// Checks, before any work, that `path` is or can become a folder.
pub fn check_dir(path: &Path, flag: &str) -> Result<()> {
    if path.exists() {
        if !path.is_dir() {
            bail!("{flag} {}: exists and is not a folder", path.display());
        }
        return check_writable(path, flag, path);
    }
    check_writable(&existing_ancestor(&path.join("x")), flag, path)
}

/// The temporary file that `path` is written through, in its folder (made if needed).
pub fn temporary_beside(path: &Path) -> Result<PathBuf> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let name = path
        .file_name()
        .with_context(|| format!("{} has no file name", path.display()))?;
    Ok(path.with_file_name(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// Writes `bytes` to `path` through a temporary file beside it and a rename, creating the
/// folder if needed: readers see the old file or the new one, never a part.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temporary_beside(path)?;
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing {}", path.display()))
}

/// Encodes an image in memory in `format` and writes it with [`write_atomic`].
pub fn write_image(
    path: &Path,
    image: &image::DynamicImage,
    format: image::ImageFormat,
) -> Result<()> {
    let mut bytes = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut bytes, format)
        .with_context(|| format!("encoding {}", path.display()))?;
    write_atomic(path, bytes.get_ref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_name_the_problem_and_writes_replace_whole_files() {
        let dir = std::env::temp_dir().join(format!("conetrace-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let err = |r: Result<()>| format!("{:#}", r.unwrap_err());
        assert!(err(check_file(&dir.join("a.jpg"), &["png"], "--out")).contains("not `.jpg`"));
        assert!(err(check_file(&dir, &["png"], "--out")).contains("is a folder"));
        assert!(check_file(&dir.join("new/deeper/a.png"), &["png"], "--out").is_ok());
        let file = dir.join("f.png");
        write_atomic(&file, b"old").unwrap();
        assert!(err(check_file(&file.join("x.png"), &["png"], "--out")).contains("not a folder"));
        assert!(err(check_dir(&file, "--out-dir")).contains("not a folder"));
        write_atomic(&file, b"new").unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"new");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
