//! The files of a run directory: writes that never leave a half-written result (the whole content
//! goes to a temp file beside the target, is synced, and is renamed over it; then the directory is
//! synced, so the rename itself survives a crash), the temp files an interrupted write leaves and
//! their clean-up, what makes a directory someone else's, and the lock that keeps a second process
//! out of a directory in use. Checkpoints, episodes and every harness result file use it.

use anyhow::{Context, Result, bail};
use std::fs::{self, File};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file of a run directory (it holds the PID of the process that holds the lock).
pub const LOCK_FILE: &str = ".lock";

/// Whether a file name is one of this harness's own temp files (`.NAME.PID.tmp` of
/// [`write_atomic`], `NAME.tmp`): what a kill during a write leaves behind.
pub fn is_temp_name(name: &str) -> bool {
    name.ends_with(".tmp")
}

/// Removes this harness's temp files directly inside `dir` (none is ever read back: a temp file
/// is either renamed or abandoned). Returns how many it removed.
pub fn remove_temp_files(dir: &Path) -> Result<usize> {
    remove_temps(dir, |_| false)
}

/// Removes the temp files directly inside `dir` whose writer is gone: `.NAME.PID.tmp` where no
/// process PID runs (on Linux, by `/proc`; elsewhere every one), and `NAME.tmp`. For a command that
/// cleans up without holding the directory's lock (`harness report`), so that a write in flight in
/// another process is left alone. Returns how many it removed.
pub fn remove_dead_temp_files(dir: &Path) -> Result<usize> {
    remove_temps(dir, |name| {
        let pid = name
            .strip_suffix(".tmp")
            .and_then(|s| s.rsplit_once('.'))
            .and_then(|(_, pid)| pid.parse::<u32>().ok());
        pid.is_some_and(|p| {
            p == std::process::id()
                || (cfg!(target_os = "linux") && Path::new("/proc").join(p.to_string()).exists())
        })
    })
}

/// Removes the temp files directly inside `dir` except those `keep` names.
fn remove_temps(dir: &Path, keep: impl Fn(&str) -> bool) -> Result<usize> {
    let mut n = 0;
    let Ok(entries) = fs::read_dir(dir) else {
        return Ok(0);
    };
    for e in entries {
        let e = e.with_context(|| format!("reading {}", dir.display()))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if is_temp_name(&name) && e.file_type()?.is_file() && !keep(&name) {
            fs::remove_file(e.path())
                .with_context(|| format!("removing the stale temp file {}", e.path().display()))?;
            n += 1;
        }
    }
    Ok(n)
}

/// The entries of `dir` that are not this harness's temp files or lock, nor named in `own` (sorted):
/// what makes a directory without a manifest someone else's. Empty when `dir` does not exist.
pub fn foreign_entries(dir: &Path, own: &[&str]) -> Result<Vec<String>> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Ok(vec![]);
    };
    let mut names = Vec::new();
    for e in entries {
        let name = e
            .with_context(|| format!("reading {}", dir.display()))?
            .file_name()
            .to_string_lossy()
            .into_owned();
        if !is_temp_name(&name) && name != LOCK_FILE && !own.contains(&name.as_str()) {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

/// Refuses to make `dir` a run of `what` when it holds files of something else (no `manifest`),
/// naming a few of them. Temp files, the lock and the entries named in `own` (what this
/// project's own scripts put there first) do not count.
pub fn ensure_ours(dir: &Path, manifest: &str, what: &str, own: &[&str]) -> Result<()> {
    if dir.join(manifest).exists() {
        return Ok(());
    }
    let found = foreign_entries(dir, own)?;
    if !found.is_empty() {
        let shown: Vec<&str> = found.iter().take(5).map(String::as_str).collect();
        bail!(
            "{} is not empty and has no {manifest}: it is not a {what} of this harness \
             (it holds {}{}); refusing to write into it: use another --out",
            dir.display(),
            shown.join(", "),
            if found.len() > 5 {
                format!(" and {} more", found.len() - 5)
            } else {
                String::new()
            }
        );
    }
    Ok(())
}

/// A directory's manifest (`run.json`, `reproduce.json`, a training's `config.json`, `compare.json`):
/// the JSON file that says what the directory holds. `None` if there is none yet; an error naming
/// the file and what it should have been if it cannot be read as one.
pub fn read_manifest<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<Option<T>> {
    let bytes = match fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    serde_json::from_slice(&bytes)
        .map(Some)
        .with_context(|| format!("{}: not a {what}", path.display()))
}

/// Writes a manifest as pretty JSON, atomically.
pub fn write_manifest<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    write_atomic(path, serde_json::to_string_pretty(value)?.as_bytes())
}

/// An exclusive advisory lock on a run directory (`flock` on `DIR/.lock`), held until dropped;
/// the kernel releases it when the process ends, however it ends.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
}

impl DirLock {
    /// Takes the lock, or fails at once naming the process that holds it.
    pub fn acquire(dir: &Path) -> Result<Self> {
        fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join(LOCK_FILE);
        let mut file = fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                let mut pid = String::new();
                let _ = file.read_to_string(&mut pid);
                bail!(
                    "{} is in use by process {} (another harness run on the same directory); \
                     wait for it to finish or use another --out",
                    dir.display(),
                    pid.trim()
                );
            }
            Err(fs::TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("locking {}", path.display()));
            }
        }
        file.set_len(0)?;
        file.rewind()?;
        write!(file, "{}", std::process::id())?;
        file.flush()?;
        Ok(Self { _file: file })
    }
}

/// The temp file `write_atomic` writes before its rename: `.NAME.PID.tmp` in the same directory.
pub fn temp_path(path: &Path) -> Result<PathBuf> {
    let name = path
        .file_name()
        .with_context(|| format!("output path {} has no file name", path.display()))?
        .to_string_lossy();
    Ok(parent_dir(path).join(format!(".{name}.{}.tmp", std::process::id())))
}

fn parent_dir(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Writes `bytes` to `path` atomically, creating its directory if needed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = parent_dir(path);
    fs::create_dir_all(dir).with_context(|| format!("creating directory {}", dir.display()))?;
    let tmp = temp_path(path)?;
    let written = (|| -> Result<()> {
        let mut f = File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        f.write_all(bytes)
            .with_context(|| format!("writing {}", tmp.display()))?;
        f.sync_all()
            .with_context(|| format!("syncing {}", tmp.display()))?;
        fs::rename(&tmp, path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
    })();
    if written.is_err() {
        // A full disk or a failed rename leaves no debris.
        let _ = fs::remove_file(&tmp);
    }
    written?;
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// One field where a directory's manifest and a command's differ: its dotted path (`train.races`)
/// and both values, shown as `path: old → new`.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldChange {
    pub path: String,
    pub old: serde_json::Value,
    pub new: serde_json::Value,
}

impl std::fmt::Display for FieldChange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {} → {}", self.path, self.old, self.new)
    }
}

/// Every field where `old` and `new` (a manifest's JSON and a command's) differ, objects walked
/// down to their leaves, in key order: what a run directory that refuses a command says differs.
pub fn field_changes(old: &serde_json::Value, new: &serde_json::Value) -> Vec<FieldChange> {
    fn walk(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<FieldChange>) {
        const NULL: serde_json::Value = serde_json::Value::Null;
        match (a, b) {
            (serde_json::Value::Object(a), serde_json::Value::Object(b)) => {
                let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
                for k in keys {
                    let sub = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(
                        &sub,
                        a.get(k).unwrap_or(&NULL),
                        b.get(k).unwrap_or(&NULL),
                        out,
                    );
                }
            }
            _ if a != b => out.push(FieldChange {
                path: path.to_string(),
                old: a.clone(),
                new: b.clone(),
            }),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk("", old, new, &mut out);
    out
}

/// [`field_changes`] as one line: `a: 1 → 2, b.c: "x" → "y"`.
pub fn describe_changes(old: &serde_json::Value, new: &serde_json::Value) -> String {
    let changes: Vec<String> = field_changes(old, new)
        .iter()
        .map(|c| c.to_string())
        .collect();
    changes.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temp_files_are_ours_and_go_on_cleanup() {
        let dir = std::env::temp_dir().join(format!("mcr-files-tmp-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        for n in [".run.json.123.tmp", "ckpt-00001.ckpt.tmp", LOCK_FILE] {
            fs::write(dir.join(n), "x").unwrap();
        }
        assert!(foreign_entries(&dir, &[]).unwrap().is_empty());
        ensure_ours(&dir, "run.json", "run", &[]).unwrap();
        fs::write(dir.join("notes.txt"), "mine").unwrap();
        let e = ensure_ours(&dir, "run.json", "run", &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("notes.txt") && e.contains("no run.json"), "{e}");
        // What the project's own scripts make first (reproduce.sh's slurm/ logs) is not foreign.
        ensure_ours(&dir, "run.json", "run", &["notes.txt"]).unwrap();
        assert_eq!(remove_temp_files(&dir).unwrap(), 2);
        assert_eq!(foreign_entries(&dir, &[]).unwrap(), ["notes.txt"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_second_lock_on_a_directory_names_the_holder() {
        let dir = std::env::temp_dir().join(format!("mcr-files-lock-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let held = DirLock::acquire(&dir).unwrap();
        let e = DirLock::acquire(&dir).unwrap_err().to_string();
        assert!(
            e.contains(&format!("in use by process {}", std::process::id())),
            "{e}"
        );
        drop(held);
        DirLock::acquire(&dir).unwrap();
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn writes_replaces_and_leaves_no_temp_file() {
        let dir = std::env::temp_dir().join(format!("mcr-files-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let p = dir.join("sub/a.csv");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(p.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.csv")]);
        // A failed write (the target is a directory) removes its temp file.
        assert!(write_atomic(&dir.join("sub"), b"x").is_err());
        assert!(!temp_path(&dir.join("sub")).unwrap().exists());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn field_changes_name_each_differing_leaf_with_both_values() {
        let a = serde_json::json!({"preset": "quick", "train": {"races": 60, "seed": 1}, "x": [1]});
        let b =
            serde_json::json!({"preset": "quick", "train": {"races": 500, "seed": 1}, "y": true});
        assert_eq!(
            describe_changes(&a, &b),
            "train.races: 60 → 500, x: [1] → null, y: null → true"
        );
        assert!(field_changes(&a, &a).is_empty());
    }
}
