//! Writing output files: the one rule every writer of the program follows.
//!
//! **A writer replaces only the files it names, each atomically, and removes nothing.** A file
//! is written to a temporary file in its own folder (`.NAME.tmp-PID-N`, so the rename never
//! crosses a file system) and renamed over its name: a reader, or a run interrupted part-way,
//! sees the old file or the new one, never a torn one. Whatever else a folder holds (another
//! command's results, a search store, the user's own files) is never touched; a temporary file
//! that could not be renamed is removed (it is the writer's own).
//!
//! [`OutputDir`] is an output folder (`--out`): created if missing, never emptied or moved;
//! [`OutputDir::write_all`] writes a command's files, all computed beforehand, so a command
//! that fails while computing has replaced nothing.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A file or folder that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write to {}: {source}", path.display())]
pub struct WriteError {
    /// The file or folder.
    pub path: PathBuf,
    /// What the system said.
    pub source: std::io::Error,
}

fn error(path: &Path) -> impl FnOnce(std::io::Error) -> WriteError + '_ {
    move |source| WriteError {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `bytes` to `path` atomically: into a temporary file beside it, flushed to disk, then
/// renamed over `path` (which is replaced if it is a file; a folder there is an error). On
/// failure `path` is as it was and the temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let fail = error(path);
    let name = path.file_name().ok_or_else(|| {
        fail(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path names no file",
        ))
    })?;
    if path.is_dir() {
        return Err(error(path)(std::io::Error::new(
            std::io::ErrorKind::IsADirectory,
            "a folder of that name exists",
        )));
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(
        ".{}.tmp-{}-{n}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let written = (|| {
        // `create_new`: never truncate a file this run did not create.
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        error(path)(e)
    })
}

/// An output folder: created (with its parents) if missing; writing into it replaces only
/// the files named, each atomically ([`write_atomic`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputDir {
    path: PathBuf,
}

impl OutputDir {
    /// The folder `path`, created if missing. A file (not a folder) of that name is an error.
    pub fn create(path: &Path) -> Result<OutputDir, WriteError> {
        if path.exists() && !path.is_dir() {
            return Err(error(path)(std::io::Error::new(
                std::io::ErrorKind::NotADirectory,
                "it exists and is not a folder",
            )));
        }
        std::fs::create_dir_all(path).map_err(error(path))?;
        Ok(OutputDir {
            path: path.to_path_buf(),
        })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the file `name` (a plain file name, no folder part) in the folder atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), WriteError> {
        let path = self.path.join(name);
        if Path::new(name).file_name() != Some(name.as_ref()) {
            return Err(error(&path)(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "an output file name must not contain a folder",
            )));
        }
        write_atomic(&path, bytes)
    }

    /// Writes every `(name, contents)` of `files` (see [`OutputDir::write`]), in order; stops at
    /// the first failure (the files before it are written, each whole).
    pub fn write_all<S: AsRef<[u8]>>(&self, files: &[(String, S)]) -> Result<(), WriteError> {
        files
            .iter()
            .try_for_each(|(name, bytes)| self.write(name, bytes.as_ref()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("shimmy-write-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn an_output_folder_replaces_its_own_files_and_keeps_every_other() {
        let d = scratch("keep");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("precious.txt"), "x").unwrap();
        std::fs::write(d.join("a.json"), "old").unwrap();
        let out = OutputDir::create(&d).unwrap();
        out.write_all(&[("a.json".to_string(), "new"), ("b.svg".to_string(), "b")])
            .unwrap();
        assert_eq!(
            std::fs::read_to_string(d.join("precious.txt")).unwrap(),
            "x"
        );
        assert_eq!(std::fs::read_to_string(d.join("a.json")).unwrap(), "new");
        assert_eq!(std::fs::read_to_string(d.join("b.svg")).unwrap(), "b");
        // No temporary file is left behind.
        let mut names: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["a.json", "b.svg", "precious.txt"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let d = scratch("fail");
        std::fs::create_dir_all(d.join("x.json")).unwrap();
        let out = OutputDir::create(&d).unwrap();
        let e = out.write("x.json", b"new").unwrap_err();
        assert!(e.to_string().contains("x.json"), "{e}");
        assert!(d.join("x.json").is_dir());
        assert!(out.write("../escape.txt", b"no").is_err());
        assert!(!d.parent().unwrap().join("escape.txt").exists());
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_file_where_the_folder_should_be_is_refused_untouched() {
        let d = scratch("file");
        std::fs::write(&d, "mine").unwrap();
        assert!(OutputDir::create(&d).is_err());
        assert_eq!(std::fs::read_to_string(&d).unwrap(), "mine");
        std::fs::remove_file(&d).unwrap();
    }
}
