//! Every file the tools write goes through here (issue 25): it is written to a temporary file
//! in the same folder ([`temp_path`]), flushed and synced to disk, then renamed over the final
//! path and the folder synced ([`commit`]), so a crash or a failure leaves either the old file
//! or the whole new one, never half of one (the rename is atomic within a folder; without the
//! sync, a power loss after the rename can leave the new name on an empty file). A temporary
//! file that is not committed is removed ([`Staged`]'s `Drop`). This module owns only the
//! mechanics of writing a file safely; what goes into a file is its caller's.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary file beside `path`: `<stem>.partial.<ext>` (`<name>.partial` without an
/// extension). The extension stays last because some writers (the PNG encoder) choose the
/// format by it.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = match (path.file_stem(), path.extension()) {
        (Some(stem), Some(ext)) => {
            let mut n = stem.to_owned();
            n.push(".partial.");
            n.push(ext);
            n
        }
        _ => {
            let mut n = path.file_name().unwrap_or_default().to_owned();
            n.push(".partial");
            n
        }
    };
    path.with_file_name(name)
}

/// The folder of `path` ("." for a bare file name).
fn folder(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Syncs the written temporary file `tmp` to disk, renames it over `path` and syncs the
/// folder (best effort: some file systems cannot sync a folder; the file is complete and in
/// place either way).
pub fn commit(tmp: &Path, path: &Path) -> std::io::Result<()> {
    File::open(tmp)?.sync_all()?;
    std::fs::rename(tmp, path)?;
    let _ = File::open(folder(path)).and_then(|d| d.sync_all());
    Ok(())
}

/// A file being written: a temporary file beside its path until [`Staged::commit`].
#[derive(Debug)]
pub struct Staged {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<File>>,
}

impl Staged {
    /// Starts writing `path` (through its [`temp_path`]).
    pub fn create(path: &Path) -> std::io::Result<Staged> {
        let tmp = temp_path(path);
        let file = File::create(&tmp)?;
        Ok(Staged {
            path: path.to_path_buf(),
            tmp,
            out: Some(BufWriter::new(file)),
        })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes, syncs and renames the file into place.
    pub fn commit(mut self) -> std::io::Result<PathBuf> {
        if let Some(mut out) = self.out.take() {
            out.flush()?;
            out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        }
        std::fs::rename(&self.tmp, &self.path)?;
        let _ = File::open(folder(&self.path)).and_then(|d| d.sync_all());
        Ok(self.path.clone())
    }
}

impl Write for Staged {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.out {
            Some(out) => out.write(buf),
            None => Err(std::io::Error::other("the file was already committed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.out {
            Some(out) => out.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for Staged {
    /// Not committed (an error path): the temporary file goes, the final path is untouched.
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `path` safely (a [`Staged`] file, committed).
pub fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = Staged::create(path)?;
    f.write_all(bytes)?;
    f.commit().map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("lfd-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_file_appears_whole_or_not_at_all() {
        let d = dir("whole");
        let path = d.join("out.csv");
        std::fs::write(&path, "old\n").unwrap();
        {
            let mut f = Staged::create(&path).unwrap();
            f.write_all(b"new, half").unwrap();
            // Dropped without commit (a failure mid-way): the old file stays, no temp is left.
        }
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old\n");
        assert!(!temp_path(&path).exists());
        write_file(&path, b"new\n").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new\n");
        assert_eq!(
            std::fs::read_dir(&d).unwrap().count(),
            1,
            "a temporary file was left"
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn the_temporary_file_keeps_the_extension_and_the_folder() {
        assert_eq!(
            temp_path(Path::new("figs/q_values.png")),
            Path::new("figs/q_values.partial.png")
        );
        assert_eq!(temp_path(Path::new("README")), Path::new("README.partial"));
    }
}
