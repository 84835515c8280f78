//! Atomic checkpoint files: write everything into a fresh folder, then rename it into place, so an
//! interruption or a full disk never leaves a half-written checkpoint where the last good one was.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

const DIR: &str = "checkpoint";

/// A checkpoint's files, `(name, bytes)`.
pub type Files = Vec<(String, Vec<u8>)>;

/// Writes `files` as `out/checkpoint/` atomically (old checkpoint kept until the new one is whole).
pub fn write(out: &Path, files: &[(String, Vec<u8>)]) -> Result<()> {
    write_with(out, files, &mut |path, bytes| {
        let mut f = std::fs::File::create(path)?;
        f.write_all(bytes)?;
        f.sync_all()
    })
}

/// [`write`] with the file writer given, so tests can make the disk fill up.
fn write_with(
    out: &Path,
    files: &[(String, Vec<u8>)],
    write_file: &mut dyn FnMut(&Path, &[u8]) -> std::io::Result<()>,
) -> Result<()> {
    let tmp = out.join(format!("{DIR}.tmp"));
    let old = out.join(format!("{DIR}.old"));
    let dest = out.join(DIR);
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    for (name, bytes) in files {
        let path = tmp.join(name);
        write_file(&path, bytes)
            .with_context(|| format!("cannot write {} (the previous checkpoint is intact)", path.display()))?;
    }
    if dest.exists() {
        let _ = std::fs::remove_dir_all(&old);
        std::fs::rename(&dest, &old).with_context(|| format!("cannot move {} aside", dest.display()))?;
    }
    std::fs::rename(&tmp, &dest).with_context(|| format!("cannot rename {} into place", tmp.display()))?;
    let _ = std::fs::remove_dir_all(&old);
    Ok(())
}

/// Reads `out/checkpoint/` (or the previous one if a crash interrupted the swap), if any.
pub fn read(out: &Path) -> Result<Option<Files>> {
    let dir = [out.join(DIR), out.join(format!("{DIR}.old"))].into_iter().find(|d| d.is_dir());
    let Some(dir) = dir else { return Ok(None) };
    let mut files = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("cannot list {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    paths.sort();
    for path in paths {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_owned();
        let bytes = std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        files.push((name, bytes));
    }
    Ok(Some(files))
}

/// Removes `out/checkpoint/` and whatever an interrupted swap left beside it.
pub fn remove(out: &Path) -> Result<()> {
    for dir in [DIR.to_owned(), format!("{DIR}.old"), format!("{DIR}.tmp")] {
        let path = out.join(dir);
        if path.exists() {
            std::fs::remove_dir_all(&path).with_context(|| format!("cannot remove {}", path.display()))?;
        }
    }
    Ok(())
}

/// Writes one file atomically: a temporary sibling of this process's own, then rename (so two
/// processes writing the same file never share the temporary one).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut name = path.file_name().unwrap_or_default().to_owned();
    name.push(format!(".tmp.{}", std::process::id()));
    let tmp = path.with_file_name(name);
    let mut f = std::fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    f.write_all(bytes).and_then(|()| f.sync_all()).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot rename into {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files(tag: u8) -> Files {
        vec![("a.json".into(), vec![tag; 10]), ("b.safetensors".into(), vec![tag; 1000])]
    }

    #[test]
    fn a_full_disk_leaves_the_previous_checkpoint_intact() {
        let out = std::env::temp_dir().join(format!("adversar-ckpt-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&out).unwrap();
        write(&out, &files(1)).unwrap();
        let mut n = 0;
        let err = write_with(&out, &files(2), &mut |path, bytes| {
            n += 1;
            if n == 2 {
                return Err(std::io::Error::from_raw_os_error(28)); // ENOSPC
            }
            std::fs::write(path, bytes)
        })
        .unwrap_err();
        let msg = format!("{err:#}");
        assert!(msg.contains("previous checkpoint is intact") && msg.contains("b.safetensors"), "{msg}");
        assert_eq!(read(&out).unwrap().unwrap(), files(1));
        write(&out, &files(3)).unwrap();
        assert_eq!(read(&out).unwrap().unwrap(), files(3));
        std::fs::remove_dir_all(&out).unwrap();
    }
}
