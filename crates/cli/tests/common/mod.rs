//! Helpers the CLI's integration tests share: the built `tomp`, scratch folders, JSON and joint
//! lists.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs the built `tomp` with `args`: (success, stdout, stderr).
pub fn tomp(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tomp"))
        .args(args)
        .output()
        .expect("tomp runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// [`tomp`] that must succeed; its stdout.
pub fn run(args: &[&str]) -> String {
    let (ok, out, err) = tomp(args);
    assert!(ok, "tomp {args:?} failed:\n{out}\n{err}");
    out
}

/// A fresh folder `tomp-TAG-NAME-PID` in the temporary directory.
pub fn scratch(tag: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tomp-{tag}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A JSON file.
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A joint vector as `tomp` takes it (`a,b,c`, round-trip digits).
pub fn csv(q: &[f64]) -> String {
    q.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}
