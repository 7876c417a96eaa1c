//! Output files that appear whole or not at all: written to a fresh temporary file beside the
//! target, fsynced, then renamed over it. Dropping an uncommitted file removes the temporary.

use crate::error::{Error, Result};
use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{SystemTime, UNIX_EPOCH};

/// Temporary files alive in this process, so a signal handler can remove them before exiting.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Directories already swept for stale temporaries by this process.
static SWEPT: Mutex<Option<HashSet<PathBuf>>> = Mutex::new(None);
const SUFFIX: &str = ".bumpbake-tmp";

/// Set once the process is exiting on a signal: no new temporary may be created.
static EXITING: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Removes every temporary file this process has open and hands how many to `exit`, still
/// holding the registry, so no temporary can be created or left behind before `exit` ends the
/// process (for a signal handler; the binary ends it with `_exit`). Should `exit` return, the
/// process aborts.
pub fn remove_live_temporaries_then(exit: impl FnOnce(usize)) -> ! {
    EXITING.store(true, Ordering::SeqCst);
    let live = LIVE.lock();
    let removed = match &live {
        Ok(live) => live.iter().filter(|p| std::fs::remove_file(p).is_ok()).count(),
        Err(_) => 0,
    };
    exit(removed);
    std::process::abort()
}

/// This machine's name as temporary names carry it: letters, digits, '_' and '-' only.
fn host_tag() -> String {
    let raw = std::fs::read_to_string("/proc/sys/kernel/hostname").or_else(|_| std::env::var("HOSTNAME")).unwrap_or_else(|_| "host".into());
    raw.trim().chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect()
}

/// The machine and process id a temporary name carries:
/// `.{name}.{host}~{pid}-{time}-{n}.bumpbake-tmp`.
fn temp_owner(name: &str) -> Option<(String, u32)> {
    let stem = name.strip_prefix('.')?.strip_suffix(SUFFIX)?;
    let tail = stem.rsplit('.').next()?;
    let (host, rest) = tail.split_once('~')?;
    Some((host.to_string(), rest.split('-').next()?.parse().ok()?))
}

/// Removes temporaries left in `dir` by bumpbake processes of this machine that no longer run
/// (killed by SIGKILL or a power cut). Another machine's temporaries in a shared directory are
/// never touched: their process ids mean nothing here. Once per directory per process; Linux
/// only (other systems keep them, which is safe).
fn sweep_stale(dir: &Path) {
    let Ok(mut swept) = SWEPT.lock() else { return };
    if !swept.get_or_insert_with(HashSet::new).insert(dir.to_path_buf()) {
        return;
    }
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let host = host_tag();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if let Some((owner, pid)) = temp_owner(&name) {
            if owner == host && pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
}

/// A temporary file that becomes `target` on [`AtomicFile::commit`].
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Creates the temporary file in `target`'s directory. The name is unique to this process
    /// and moment and the file is created exclusively, so nothing planted at that name (a
    /// symlink included) is followed or overwritten.
    pub fn create(target: &Path) -> Result<Self> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = target.file_name().ok_or_else(|| Error::Usage(format!("{}: not a file name", target.display())))?.to_string_lossy();
        let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        sweep_stale(&dir);
        let temp = dir.join(format!(".{name}.{}~{}-{nanos:x}-{n}{SUFFIX}", host_tag(), std::process::id()));
        // Created and registered under the registry's lock, so a signal handler sees it.
        let mut live = LIVE.lock().map_err(|_| Error::Internal("the temporary-file registry is poisoned".into()))?;
        if EXITING.load(Ordering::SeqCst) {
            return Err(Error::Internal("bumpbake is stopping on a signal".into()));
        }
        let file = OpenOptions::new().write(true).create_new(true).open(&temp).map_err(|e| Error::io(target, e))?;
        live.push(temp.clone());
        drop(live);
        Ok(Self { target: target.to_path_buf(), temp, writer: Some(BufWriter::with_capacity(1 << 20, file)) })
    }

    /// The path the file will have once committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The writer for the file's contents.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer.as_mut().expect("writer lives until commit")
    }

    /// Flushes, fsyncs and renames the file into place, then fsyncs the directory.
    pub fn commit(mut self) -> Result<()> {
        let writer = self.writer.take().expect("writer lives until commit");
        let file = writer.into_inner().map_err(|e| Error::io(&self.target, e.into_error()))?;
        file.sync_all().map_err(|e| Error::io(&self.target, e))?;
        drop(file);
        let renamed = std::fs::rename(&self.temp, &self.target);
        self.forget();
        if let Err(e) = renamed {
            let _ = std::fs::remove_file(&self.temp);
            return Err(Error::io(&self.target, e));
        }
        if let Some(dir) = self.target.parent().filter(|d| !d.as_os_str().is_empty()) {
            // Makes the rename durable; not every platform can open a directory, so best effort.
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writer().write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.writer().flush()
    }
}

impl std::io::Seek for AtomicFile {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.writer().seek(pos)
    }
}

impl AtomicFile {
    fn forget(&self) {
        if let Ok(mut live) = LIVE.lock() {
            live.retain(|p| p != &self.temp);
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = std::fs::remove_file(&self.temp);
            self.forget();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stale_temporaries_of_dead_processes_are_swept_and_live_ones_kept() {
        let dir = tempfile::tempdir().unwrap();
        // pid 4194304 is above Linux's largest pid: never alive.
        let host = host_tag();
        let stale = dir.path().join(format!(".out.png.{host}~4194304-1f-0.bumpbake-tmp"));
        let ours = dir.path().join(format!(".out.png.{host}~{}-1f-0.bumpbake-tmp", std::process::id()));
        let elsewhere = dir.path().join(".out.png.another_machine~4194304-1f-0.bumpbake-tmp");
        let other = dir.path().join("keep.png");
        for p in [&stale, &ours, &elsewhere, &other] {
            std::fs::write(p, b"x").unwrap();
        }
        assert_eq!(temp_owner(".out.png.a-b_c~4194304-1f-0.bumpbake-tmp"), Some(("a-b_c".into(), 4194304)));
        let f = AtomicFile::create(&dir.path().join("out.png")).unwrap();
        drop(f);
        assert!(!stale.exists() && ours.exists() && elsewhere.exists() && other.exists());
    }

    #[test]
    fn uncommitted_files_leave_nothing_and_committed_ones_replace_the_target() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.png");
        std::fs::write(&target, b"old").unwrap();
        {
            let mut f = AtomicFile::create(&target).unwrap();
            f.write_all(b"half").unwrap();
        }
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"new").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
