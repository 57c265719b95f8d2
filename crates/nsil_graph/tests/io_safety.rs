//! Reading and writing files safely: text that is not UTF-8 is a positioned format error, and
//! the atomic writer replaces only regular files and creates files as the umask says.

use std::fs;
use std::path::{Path, PathBuf};

use nsil_graph::io::{read_json, save_json, write_atomic};
use nsil_graph::{LabelledGraph, ReadError};

/// A fresh, empty folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nsil-io-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn graph() -> LabelledGraph {
    let mut g = LabelledGraph::new();
    g.add_node("s0").unwrap();
    g
}

#[test]
fn non_utf8_graph_file_is_a_format_error_at_the_first_bad_byte() {
    let dir = scratch("utf8");
    let path = dir.join("g.json");
    fs::write(&path, b"{\n  \"format\": \"nsil-gr\xe9ph\",\n}").unwrap();
    match read_json(&path) {
        Err(ReadError::Format(e)) => {
            assert_eq!((e.line, e.column), (2, 21), "{e}");
            assert_eq!(e.path.as_deref(), Some(path.as_path()));
            assert!(
                e.reason.contains("not UTF-8") && e.reason.contains("0xe9"),
                "{e}"
            );
        }
        other => panic!("expected a format error, got {other:?}"),
    }
    // Multi-byte characters before the bad byte count as one column each.
    fs::write(
        &path,
        "{\"attrs\": \"é\u{1F600}"
            .bytes()
            .chain([0xff])
            .collect::<Vec<u8>>(),
    )
    .unwrap();
    match read_json(&path) {
        Err(ReadError::Format(e)) => assert_eq!((e.line, e.column), (1, 14), "{e}"),
        other => panic!("expected a format error, got {other:?}"),
    }
    fs::remove_dir_all(dir).unwrap();
}

fn refused(path: &Path, what: &str) {
    let e = save_json(&graph(), path).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput, "{e}");
    assert!(e.to_string().contains(&format!("it is {what}")), "{e}");
    // Nothing was left behind: no temporary file next to it.
    let dir = path.parent().unwrap();
    let stray: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
}

#[cfg(unix)]
#[test]
fn only_regular_files_are_replaced() {
    let dir = scratch("kinds");
    let target = dir.join("target.json");
    fs::write(&target, "keep me").unwrap();
    let link = dir.join("link.json");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    refused(&link, "a symlink");
    assert_eq!(fs::read_to_string(&target).unwrap(), "keep me");
    assert!(fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());

    let folder = dir.join("folder.json");
    fs::create_dir(&folder).unwrap();
    refused(&folder, "a folder");

    let fifo = dir.join("fifo.json");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        refused(&fifo, "a FIFO");
    }
    refused(Path::new("/dev/null"), "a device");

    // A regular file is replaced; a new one is created.
    save_json(&graph(), &target).unwrap();
    assert!(fs::read_to_string(&target).unwrap().contains("\"s0\""));
    let fresh = dir.join("fresh.json");
    write_atomic(&fresh, |w| w.write_all(b"x")).unwrap();
    assert_eq!(fs::read_to_string(&fresh).unwrap(), "x");
    fs::remove_dir_all(dir).unwrap();
}

#[cfg(unix)]
#[test]
fn new_files_follow_the_umask() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("umask");
    // The umask this process runs under, as a child shell inherits it.
    let out = std::process::Command::new("sh")
        .args(["-c", "umask"])
        .output()
        .unwrap();
    let umask = u32::from_str_radix(String::from_utf8(out.stdout).unwrap().trim(), 8).unwrap();
    let path = dir.join("g.json");
    save_json(&graph(), &path).unwrap();
    let mode = fs::metadata(&path).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o666 & !umask, "mode {mode:o} under umask {umask:o}");
    fs::remove_dir_all(dir).unwrap();
}
