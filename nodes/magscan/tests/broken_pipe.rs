//! The magscan CLI when whoever reads its output stops reading.

use std::process::Command;

/// `magscan stomach | head -1` printed a panic and a backtrace when head closed the pipe (stop 39).
#[test]
fn a_reader_that_closes_early_ends_magscan_quietly() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_magscan"))
        .args(["stomach", "--stomach", "family:3"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("magscan runs");
    drop(child.stdout.take()); // closed before magscan builds the stomach and prints
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{:?}", out.status);
    }
}

