//! What a path names before anything is read from it or written to it: an
//! input must be a regular file (a FIFO or a device would block a read, or
//! never end it), and a write lands at the end of its symbolic links, in a
//! folder that exists, never over a device, a FIFO or a socket (an output is
//! a new file renamed over the old: renaming over /dev/null would replace
//! it). Messages are one line naming the path, what it is, and the fix.

use std::fs::{FileType, Metadata};
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};

/// Symbolic links followed before the chain is taken for a loop (Linux's
/// own limit).
const MAX_LINKS: usize = 40;

/// What kind of file `t` is, for messages.
pub fn kind(t: FileType) -> &'static str {
    if t.is_file() {
        "a regular file"
    } else if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_symlink() {
        "a symbolic link"
    } else {
        "not a regular file"
    }
}

/// Fails unless `path` (links followed) is a regular file; the message
/// says what it is instead, for the caller to put after the path.
pub fn check_input(path: &Path) -> Result<Metadata, String> {
    let meta =
        std::fs::metadata(path).map_err(|e| format!("cannot be read ({e}); check the path"))?;
    if !meta.is_file() {
        return Err(format!(
            "is {}, not a regular file; give a file",
            kind(meta.file_type())
        ));
    }
    Ok(meta)
}

/// Where a write to `target` lands: its symbolic links followed to the end
/// (a dangling one where it points), in its folder made canonical, so that
/// two outputs that name one file by different paths compare equal. Fails
/// if it names no file, its folder does not exist, its links loop, or what
/// it lands on exists and is not a regular file.
pub fn landing(target: &Path) -> Result<PathBuf, String> {
    let mut path = target.to_path_buf();
    for _ in 0..=MAX_LINKS {
        if path.file_name().is_none() {
            return Err("it names no file; give a file name".into());
        }
        let meta = match std::fs::symlink_metadata(&path) {
            Ok(meta) => meta,
            // Not there: a new file is made here.
            Err(_) => return in_canonical_folder(&path),
        };
        if meta.file_type().is_symlink() {
            let link = std::fs::read_link(&path).map_err(|e| e.to_string())?;
            path = path.parent().unwrap_or(Path::new("")).join(link);
            continue;
        }
        if !meta.is_file() {
            return Err(format!(
                "it is {}; give the path of a regular file (an output is written \
                 beside it and renamed over it, which would replace it)",
                kind(meta.file_type())
            ));
        }
        return in_canonical_folder(&path);
    }
    Err(format!(
        "its symbolic links go round (more than {MAX_LINKS}); give a file name"
    ))
}

fn in_canonical_folder(path: &Path) -> Result<PathBuf, String> {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let canonical = folder
        .canonicalize()
        .ok()
        .filter(|f| f.is_dir())
        .ok_or_else(|| {
            format!(
                "the folder {} does not exist; create it first",
                folder.display()
            )
        })?;
    let name = path
        .file_name()
        .ok_or("it names no file; give a file name")?;
    Ok(canonical.join(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("caustics-files-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn links_are_followed_to_the_end_and_loops_refused() {
        let dir = scratch("links");
        std::fs::write(dir.join("frame0.png"), b"x").unwrap();
        std::os::unix::fs::symlink("frame0.png", dir.join("b")).unwrap();
        std::os::unix::fs::symlink("b", dir.join("a.gif")).unwrap();
        let canonical = dir.canonicalize().unwrap();
        assert_eq!(
            landing(&dir.join("a.gif")).unwrap(),
            canonical.join("frame0.png")
        );
        // `sub` does not exist yet: no folder to land in.
        assert!(landing(&dir.join("sub/../frame0.png")).is_err());
        std::fs::create_dir(dir.join("sub")).unwrap();
        assert_eq!(
            landing(&dir.join("sub/../frame0.png")).unwrap(),
            canonical.join("frame0.png")
        );
        std::os::unix::fs::symlink("loop2", dir.join("loop1")).unwrap();
        std::os::unix::fs::symlink("loop1", dir.join("loop2")).unwrap();
        assert!(landing(&dir.join("loop1"))
            .unwrap_err()
            .contains("go round"));
        // Dangling: where it points.
        std::os::unix::fs::symlink("new.png", dir.join("dangling")).unwrap();
        assert_eq!(
            landing(&dir.join("dangling")).unwrap(),
            canonical.join("new.png")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn devices_fifos_and_folders_are_not_outputs_or_inputs() {
        let dir = scratch("kinds");
        let fifo = dir.join("fifo");
        let status = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(status.success());
        for path in [Path::new("/dev/null"), fifo.as_path(), dir.as_path()] {
            let e = landing(path).unwrap_err();
            assert!(
                e.contains("give the path of a regular file"),
                "{path:?}: {e}"
            );
            let e = check_input(path).unwrap_err();
            assert!(e.contains("not a regular file"), "{path:?}: {e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
