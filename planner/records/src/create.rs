//! A run folder is written once: made new for each run (an existing one refused, or moved aside
//! when asked, never written over), and held by a lock file while a run writes it, so that two
//! runs cannot share it and `planner report` does not evaluate a run still going.

use super::{RunFile, RunFolder};
use std::io::Write;
use std::path::{Path, PathBuf};

/// What to do when the folder for a run exists already.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Refuse to run.
    Refuse,
    /// Move it aside (to `NAME.replaced-N`, the first N free) and make a new one.
    MoveAside,
}

/// Why a run folder cannot be made or held.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// It exists and was not to be replaced.
    #[error(
        "{}: exists already; a run folder is written once (give another --out, or --force to move the old one aside)",
        .0.display()
    )]
    Exists(PathBuf),
    /// A run holds it.
    #[error("{}: a run is writing this folder (process {pid}, its lock {})", dir.display(), RunFile::Lock.name())]
    Locked {
        /// The folder.
        dir: PathBuf,
        /// The process writing it.
        pid: u32,
    },
    /// The file system refused.
    #[error("{}: {source}", path.display())]
    Io {
        /// What was being made.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> FolderError + '_ {
    move |source| FolderError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A run folder made for one run, and where an earlier one at its place was moved.
#[derive(Debug)]
pub struct Created {
    /// The new folder, locked.
    pub lock: RunLock,
    /// Where the folder that was there went.
    pub moved_aside: Option<PathBuf>,
}

impl RunFolder {
    /// Makes a new, empty run folder at `dir`, and locks it.
    pub fn create(dir: &Path, existing: Existing) -> Result<Created, FolderError> {
        let mut moved_aside = None;
        if dir.exists() {
            if existing == Existing::Refuse {
                return Err(FolderError::Exists(dir.to_path_buf()));
            }
            if let Some(pid) = live_lock(dir) {
                return Err(FolderError::Locked {
                    dir: dir.to_path_buf(),
                    pid,
                });
            }
            let name = dir.file_name().unwrap_or_default().to_string_lossy();
            let aside = (1..)
                .map(|n| dir.with_file_name(format!("{name}.replaced-{n}")))
                .find(|p| !p.exists())
                .expect("a free name");
            std::fs::rename(dir, &aside).map_err(io(dir))?;
            moved_aside = Some(aside);
        }
        if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(io(parent))?;
        }
        // Atomic: of two runs making the same folder, one gets it.
        std::fs::create_dir(dir).map_err(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => FolderError::Exists(dir.to_path_buf()),
            _ => io(dir)(e),
        })?;
        let lock = RunLock::take(RunFolder::at(dir))?;
        Ok(Created { lock, moved_aside })
    }
}

impl RunFolder {
    /// Locks the existing run folder at `dir` to go on with its run (a resumption): refused
    /// while a live process holds it; a lock its dead writer left (a power cut, a kill) is
    /// taken over.
    pub fn reopen(dir: &Path) -> Result<RunLock, FolderError> {
        if !dir.is_dir() {
            return Err(io(dir)(std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "no such run folder",
            )));
        }
        if let Some(pid) = live_lock(dir) {
            return Err(FolderError::Locked {
                dir: dir.to_path_buf(),
                pid,
            });
        }
        let lock = dir.join(RunFile::Lock.name());
        match std::fs::remove_file(&lock) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io(&lock)(e)),
        }
        RunLock::take(RunFolder::at(dir))
    }
}

/// The process whose lock holds `dir`, if that process is alive.
pub fn live_lock(dir: &Path) -> Option<u32> {
    let text = std::fs::read_to_string(dir.join(RunFile::Lock.name())).ok()?;
    let pid: u32 = text.split_whitespace().next()?.parse().ok()?;
    alive(pid).then_some(pid)
}

/// Whether process `pid` runs (on Linux, by its `/proc` entry; elsewhere a lock is taken as
/// held).
fn alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        // A killed writer not yet reaped by its parent is a zombie: dead, whatever /proc says.
        match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
            Ok(stat) => !matches!(
                stat.rsplit_once(')')
                    .and_then(|(_, rest)| rest.trim_start().chars().next()),
                Some('Z' | 'X')
            ),
            Err(_) => false,
        }
    } else {
        true
    }
}

/// A run's hold on its folder: `run.lock` with the process id, removed when the run ends
/// (dropped). A lock left by a process that died (a power cut) is stale and does not hold.
#[derive(Debug)]
pub struct RunLock {
    folder: RunFolder,
}

impl RunLock {
    fn take(folder: RunFolder) -> Result<RunLock, FolderError> {
        let path = folder.path(RunFile::Lock);
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .map_err(io(&path))?;
        writeln!(f, "{} planner run", std::process::id()).map_err(io(&path))?;
        Ok(RunLock { folder })
    }

    /// The folder held.
    pub fn folder(&self) -> &RunFolder {
        &self.folder
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(self.folder.path(RunFile::Lock));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("records-create-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_folder_is_made_once_and_an_old_one_is_moved_aside_only_when_asked() {
        let dir = scratch("once");
        let first = RunFolder::create(&dir, Existing::Refuse).unwrap();
        assert!(dir.join("run.lock").exists());
        assert_eq!(live_lock(&dir), Some(std::process::id()));
        std::fs::write(dir.join("track.csv"), "kept").unwrap();
        // Held by a live run: neither refused-as-existing nor moved from under it.
        assert!(matches!(
            RunFolder::create(&dir, Existing::MoveAside),
            Err(FolderError::Locked { .. })
        ));
        drop(first);
        assert!(!dir.join("run.lock").exists());
        let e = RunFolder::create(&dir, Existing::Refuse).unwrap_err();
        assert!(e.to_string().contains("exists already"), "{e}");
        assert_eq!(
            std::fs::read_to_string(dir.join("track.csv")).unwrap(),
            "kept"
        );
        let second = RunFolder::create(&dir, Existing::MoveAside).unwrap();
        let aside = second.moved_aside.clone().unwrap();
        assert!(aside.ends_with(format!(
            "{}.replaced-1",
            dir.file_name().unwrap().to_string_lossy()
        )));
        assert_eq!(
            std::fs::read_to_string(aside.join("track.csv")).unwrap(),
            "kept"
        );
        assert!(!dir.join("track.csv").exists());
        drop(second);
        let third = RunFolder::create(&dir, Existing::MoveAside).unwrap();
        assert!(
            third
                .moved_aside
                .as_ref()
                .unwrap()
                .to_string_lossy()
                .ends_with(".replaced-2")
        );
        drop(third);
        for d in [
            dir.clone(),
            aside,
            dir.with_file_name(format!(
                "{}.replaced-2",
                dir.file_name().unwrap().to_string_lossy()
            )),
        ] {
            let _ = std::fs::remove_dir_all(d);
        }
    }

    #[test]
    fn a_lock_left_by_a_dead_process_does_not_hold() {
        let dir = scratch("stale");
        std::fs::create_dir_all(&dir).unwrap();
        // No process has this id: pid_max is at most 2^22 on Linux.
        std::fs::write(dir.join("run.lock"), "4294967 planner run\n").unwrap();
        assert_eq!(live_lock(&dir), None);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
