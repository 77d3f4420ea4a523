//! Files whole or absent: every writer of the package goes through [`write_files`].
//!
//! A regular file (or a path that does not exist yet) is written to a temporary file beside
//! it (same folder, so the rename cannot cross file systems), flushed and synced to disk, and
//! renamed over the target only when everything was written: a failure midway (a full disk,
//! `RLIMIT_FSIZE`, an error of the code that makes the bytes) leaves the previous file, or
//! none, and removes the temporary file. A target that is not a regular file (`/dev/stdout`,
//! a pipe, `/dev/full`, a terminal) is written in place, never replaced, and its write and
//! flush errors are reported all the same (`sync` is skipped where such a file cannot sync).
//! A symbolic link is followed: its target is replaced, the link stays.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The error of writing `path`, naming it (as [`crate::Error::Io`] does).
pub fn io_error(path: &Path, e: &io::Error) -> crate::Error {
    crate::Error::Io(format!("path: cannot write {}: {e}", path.display()))
}

/// Where a target really is (symbolic links followed, the folder made absolute) and whether
/// it is a regular file or absent (`true`: written to a temporary name and renamed).
fn resolve(path: &Path) -> io::Result<(PathBuf, bool)> {
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() && !m.is_dir() => Ok((path.to_path_buf(), false)),
        Ok(m) if m.is_dir() => Err(io::Error::new(
            io::ErrorKind::IsADirectory,
            "is a directory",
        )),
        Ok(_) => Ok((std::fs::canonicalize(path)?, true)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            // A dangling symbolic link is written through as a new file at its target.
            let real = match std::fs::read_link(path) {
                Ok(t) if t.is_absolute() => t,
                Ok(t) => path.parent().unwrap_or(Path::new("")).join(t),
                Err(_) => path.to_path_buf(),
            };
            Ok((real, true))
        }
        Err(e) => Err(e),
    }
}

/// Whether `path` is an existing file that is not a regular file or a folder (a device, a
/// pipe, a socket: written in place).
pub fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A fresh temporary name beside `target`: `.NAME.PID.N.tmp`, hidden, never an existing file.
fn temp_beside(target: &Path) -> io::Result<(PathBuf, File)> {
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = target
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e),
        }
    }
}

/// Flushes `w` and syncs its file, reporting every error. `regular`: a file that must reach
/// the disk (`fsync`); else a device or pipe, where `fsync`'s "not supported" is no error.
fn finish(w: BufWriter<File>, regular: bool) -> io::Result<File> {
    let f = w
        .into_inner()
        .map_err(std::io::IntoInnerError::into_error)?;
    match f.sync_all() {
        Ok(()) => Ok(f),
        Err(e) if !regular && sync_unsupported(&e) => Ok(f),
        Err(e) => Err(e),
    }
}

/// The errors `fsync` gives on files that cannot be synced (pipes, terminals, some devices).
fn sync_unsupported(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::InvalidInput | io::ErrorKind::Unsupported)
        || e.raw_os_error() == Some(22) // EINVAL
        || e.raw_os_error() == Some(95) // EOPNOTSUPP
        || e.raw_os_error() == Some(25) // ENOTTY
}

/// One file of a group that [`write_files`] writes.
pub type Writer<'a> = &'a mut dyn FnMut(&mut dyn Write) -> io::Result<()>;

/// Writes each `(path, writer)` as a whole file (see the module's documentation): every
/// regular target is written to its temporary file first, and only when all of them were
/// written and synced are they renamed into place (OBJ's `.mtl` with its `.obj`). On an
/// error, every temporary file is removed and no target has changed (a device target may
/// have received part of its bytes). Errors name the path they concern.
///
/// # Errors
/// `Error::Io` naming the path when a file cannot be created, written, synced or renamed
/// (nothing is left half written).
pub fn write_files(files: &mut [(&Path, Writer<'_>)]) -> crate::Result<()> {
    let mut temps: Vec<(PathBuf, PathBuf)> = Vec::new();
    let r = write_all(files, &mut temps);
    if r.is_err() {
        for (tmp, _) in &temps {
            let _ = std::fs::remove_file(tmp);
        }
        return r;
    }
    for (i, (tmp, target)) in temps.iter().enumerate() {
        if let Err(e) = std::fs::rename(tmp, target) {
            for (t, _) in &temps[i..] {
                let _ = std::fs::remove_file(t);
            }
            return Err(io_error(target, &e));
        }
    }
    // The renames themselves reach the disk with the folder's sync (best effort: some file
    // systems cannot sync a folder).
    let mut dirs: Vec<&Path> = temps.iter().filter_map(|(_, t)| t.parent()).collect();
    dirs.dedup();
    for d in dirs {
        if let Ok(f) = File::open(if d.as_os_str().is_empty() {
            Path::new(".")
        } else {
            d
        }) {
            let _ = f.sync_all();
        }
    }
    Ok(())
}

fn write_all(
    files: &mut [(&Path, Writer<'_>)],
    temps: &mut Vec<(PathBuf, PathBuf)>,
) -> crate::Result<()> {
    for (path, write) in files.iter_mut() {
        let path: &Path = path;
        let (target, regular) = resolve(path).map_err(|e| io_error(path, &e))?;
        let file = if regular {
            let (tmp, f) = temp_beside(&target).map_err(|e| io_error(path, &e))?;
            // A replaced file keeps its permissions.
            if let Ok(m) = std::fs::metadata(&target) {
                let _ = f.set_permissions(m.permissions());
            }
            temps.push((tmp, target.clone()));
            f
        } else {
            OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(|e| io_error(path, &e))?
        };
        let mut w = BufWriter::with_capacity(1 << 16, file);
        write(&mut w).map_err(|e| io_error(path, &e))?;
        finish(w, regular).map_err(|e| io_error(path, &e))?;
    }
    Ok(())
}

/// [`write_files`] for one file whose bytes are ready.
///
/// # Errors
/// As [`write_files`].
pub fn write_bytes(path: &Path, bytes: &[u8]) -> crate::Result<()> {
    write_files(&mut [(path, &mut |w: &mut dyn Write| w.write_all(bytes))])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("misc3d-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn failure_keeps_the_old_file_and_leaves_no_temp() {
        let d = dir("keep");
        let p = d.join("a.off");
        write_bytes(&p, b"old").unwrap();
        let r = write_files(&mut [(&p, &mut |w: &mut dyn Write| {
            w.write_all(&vec![7u8; 100_000])?;
            Err(io::Error::other("colour function failed"))
        })]);
        let e = r.unwrap_err().to_string();
        assert!(
            e.contains("a.off") && e.contains("colour function failed"),
            "{e}"
        );
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(entries(&d), vec!["a.off"]);
        // A new file that fails is not there at all.
        let q = d.join("b.off");
        assert!(
            write_files(&mut [(&q, &mut |_: &mut dyn Write| Err(io::Error::other("x")))]).is_err()
        );
        assert_eq!(entries(&d), vec!["a.off"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn groups_are_renamed_together() {
        let d = dir("group");
        let (a, b) = (d.join("s.obj"), d.join("s.mtl"));
        let r = write_files(&mut [
            (&a, &mut |w: &mut dyn Write| w.write_all(b"obj")),
            (&b, &mut |_: &mut dyn Write| {
                Err(io::Error::other("mtl failed"))
            }),
        ]);
        assert!(r.is_err());
        assert!(entries(&d).is_empty(), "{:?}", entries(&d));
        write_files(&mut [
            (&a, &mut |w: &mut dyn Write| w.write_all(b"obj")),
            (&b, &mut |w: &mut dyn Write| w.write_all(b"mtl")),
        ])
        .unwrap();
        assert_eq!(entries(&d), vec!["s.mtl", "s.obj"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn devices_are_written_in_place_with_errors() {
        if Path::new("/dev/full").exists() {
            let e = write_bytes(Path::new("/dev/full"), &[0u8; 10]).unwrap_err();
            assert!(e.to_string().contains("/dev/full"), "{e}");
        }
        if Path::new("/dev/null").exists() {
            write_bytes(Path::new("/dev/null"), b"gone").unwrap();
            assert!(!std::fs::metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_file());
        }
    }

    #[cfg(unix)]
    #[test]
    fn symlinks_are_followed_and_kept() {
        let d = dir("link");
        let t = d.join("real.ply");
        write_bytes(&t, b"old").unwrap();
        let l = d.join("link.ply");
        std::os::unix::fs::symlink(&t, &l).unwrap();
        write_bytes(&l, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&l)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&t).unwrap(), b"new");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
