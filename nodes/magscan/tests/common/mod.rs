//! What the `magscan` command-line tests share: running the binary and reading its JSON.
// Each test file is its own crate and uses only some of these.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs `magscan` with `args` from the crate's folder.
pub fn magscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_magscan")).args(args).output().expect("magscan runs")
}

/// The JSON on stdout of a run that succeeded (its stderr shown when it did not).
pub fn json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// The repository's root (the workspace beside this crate's folder).
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}
