//! Writing a run's output files all-or-nothing.
//!
//! Each output is first written in full to a temporary file next to it,
//! `.NAME.spheretrace-tmp.PID`, flushed and synced ([`stage`]). Only when
//! every output of the run is staged are they renamed over their targets,
//! one after another ([`commit`]). A failure while staging (a full disk, an
//! encoder error) removes every temporary and leaves every existing target
//! as it was. A rename within one folder does not fail for want of space,
//! so in practice the targets are replaced together; should one still fail,
//! the error names it and the remaining temporaries are removed.
//!
//! - **Permissions**: a temporary replacing an existing file gets that
//!   file's mode; a new file gets `0666` less the umask, as
//!   [`std::fs::File::create`] would give it.
//! - **Signals**: the temporaries alive in this process are registered, and
//!   [`remove_live_temporaries`] (for a SIGINT/SIGTERM handler) removes
//!   them.
//! - **Crashes**: a process killed outright (SIGKILL, power loss) leaves its
//!   temporaries; the next [`stage`] of the same target removes those whose
//!   process is no longer running (the PID in the name).

use std::ffi::OsString;
use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporaries of this process not yet renamed or removed.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// What sits between an output's name and the PID in its temporary's name.
const TAG: &str = ".spheretrace-tmp.";

/// The folder that holds `path` (`.` for a bare file name).
pub fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// `.NAME.spheretrace-tmp.` for target `NAME`.
fn temp_prefix(target: &Path) -> OsString {
    let mut s = OsString::from(".");
    s.push(target.file_name().unwrap_or_default());
    s.push(TAG);
    s
}

/// The temporary file that this process writes for `target`:
/// `.NAME.spheretrace-tmp.PID` in the same folder.
pub fn temp_path(target: &Path) -> PathBuf {
    let mut name = temp_prefix(target);
    name.push(std::process::id().to_string());
    parent_dir(target).join(name)
}

/// One output written to its temporary file, waiting for [`commit`].
/// Dropping it uncommitted removes the temporary.
#[derive(Debug)]
pub struct Staged {
    temp: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl Staged {
    /// The file this output replaces or creates.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Where it is written until committed.
    pub fn temp(&self) -> &Path {
        &self.temp
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.temp);
        }
        unregister(&self.temp);
    }
}

fn register(temp: &Path) {
    LIVE.lock().unwrap_or_else(|e| e.into_inner()).push(temp.to_path_buf());
}

fn unregister(temp: &Path) {
    LIVE.lock().unwrap_or_else(|e| e.into_inner()).retain(|p| p != temp);
}

/// Removes every temporary file this process is writing or has staged but
/// not committed. For signal handlers (SIGINT, SIGTERM) that then exit.
pub fn remove_live_temporaries() {
    let live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    for temp in live.iter() {
        let _ = std::fs::remove_file(temp);
    }
}

/// The permission bits of an existing regular file at `target`.
#[cfg(unix)]
fn existing_mode(target: &Path) -> Option<u32> {
    use std::os::unix::fs::PermissionsExt;
    let meta = std::fs::metadata(target).ok()?;
    meta.is_file().then(|| meta.permissions().mode() & 0o777)
}

/// Writes one output to its temporary file (see the module docs): `write`
/// fills it through a buffer, then it is flushed and synced. Stale
/// temporaries of `target` left by dead processes are removed first. On
/// any error the temporary is removed.
pub fn stage<E: From<io::Error>>(
    target: &Path,
    write: impl FnOnce(&mut BufWriter<&File>) -> Result<(), E>,
) -> Result<Staged, E> {
    remove_stale(target);
    let temp = temp_path(target);
    // Registered before it exists, so that a signal cannot fall between
    // creating and registering it.
    register(&temp);
    let mut options = OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.mode(0o666);
    }
    let file = match options.open(&temp) {
        Ok(f) => f,
        Err(e) => {
            unregister(&temp);
            return Err(e.into());
        }
    };
    let staged = Staged { temp, target: target.to_path_buf(), committed: false };
    #[cfg(unix)]
    if let Some(mode) = existing_mode(target) {
        use std::os::unix::fs::PermissionsExt;
        file.set_permissions(std::fs::Permissions::from_mode(mode))?;
    }
    {
        let mut out = BufWriter::with_capacity(1 << 20, &file);
        write(&mut out)?;
        out.flush()?;
    }
    // Synced before the rename, so that a crash cannot leave a renamed but
    // empty file.
    file.sync_all()?;
    Ok(staged)
}

/// Renames every staged output over its target, in order. On a failure
/// the error names the target that was not replaced; the outputs after it
/// are removed (those before it are already in place).
pub fn commit(staged: Vec<Staged>) -> Result<(), (PathBuf, io::Error)> {
    for mut s in staged {
        std::fs::rename(&s.temp, &s.target).map_err(|e| (s.target.clone(), e))?;
        s.committed = true;
    }
    Ok(())
}

/// [`stage`] and [`commit`] one file.
pub fn write_atomic<E: From<io::Error>>(
    target: &Path,
    write: impl FnOnce(&mut BufWriter<&File>) -> Result<(), E>,
) -> Result<(), E> {
    let staged = stage(target, write)?;
    commit(vec![staged]).map_err(|(_, e)| E::from(e))
}

/// Removes the temporaries of `target` whose process is gone. Best
/// effort: an unreadable folder or an undeletable file is left alone.
fn remove_stale(target: &Path) {
    let prefix = temp_prefix(target);
    let Ok(entries) = std::fs::read_dir(parent_dir(target)) else { return };
    let own = std::process::id();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .as_encoded_bytes()
            .strip_prefix(prefix.as_encoded_bytes())
            .and_then(|rest| std::str::from_utf8(rest).ok())
            .and_then(|rest| rest.parse::<u32>().ok())
        else {
            continue;
        };
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        if is_file && pid != own && !process_alive(pid) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Whether a process with this id runs (or may: when in doubt, yes).
fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else { return true };
        if pid <= 0 {
            return true;
        }
        // SAFETY: signal 0 only checks that the process exists.
        if unsafe { libc::kill(pid, 0) } == 0 {
            return true;
        }
        io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}
