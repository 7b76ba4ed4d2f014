//! The workspace's binaries for end-to-end tests, and one command helper (as ripgrep's
//! tests/util.rs has): every test file finds and runs the tools the same way.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace's root (where `scenes/` is).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A workspace binary in the calling test's profile directory (target/<profile>), built when
/// absent.
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test> -> target/<profile>
    let profile_dir = exe
        .parent()
        .and_then(|d| d.parent())
        .expect("test executable lies in target/<profile>/deps")
        .to_path_buf();
    let path = profile_dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    if !path.exists() {
        let release = profile_dir.file_name().is_some_and(|p| p == "release");
        let mut cargo = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
        cargo.args(["build", "-q", "-p", name, "--bin", name]);
        if release {
            cargo.arg("--release");
        }
        let status = cargo.status().expect("running cargo build");
        assert!(status.success(), "cargo build -p {name} failed");
    }
    path
}

/// A command of one of the tools, with what a test asks of its result.
pub struct Tool {
    cmd: Command,
}

impl Tool {
    /// `name` (a workspace binary) with `args`.
    pub fn new<S: AsRef<OsStr>>(name: &str, args: impl IntoIterator<Item = S>) -> Tool {
        let mut cmd = Command::new(bin(name));
        cmd.args(args);
        Tool { cmd }
    }

    pub fn arg(mut self, a: impl AsRef<OsStr>) -> Tool {
        self.cmd.arg(a);
        self
    }

    pub fn command(&mut self) -> &mut Command {
        &mut self.cmd
    }

    /// Runs it.
    pub fn output(mut self) -> Output {
        self.cmd.output().expect("starting a workspace binary")
    }

    /// Runs it and asserts it succeeded; returns its stderr.
    pub fn succeeds(self) -> String {
        let o = self.output();
        let err = stderr(&o);
        assert!(o.status.success(), "expected success: {err}");
        err
    }

    /// Runs it and asserts the failure a user can act on: a non-zero exit, no panic, one
    /// line on stderr that names `what`. Returns the line.
    pub fn fails_clearly(self, what: &str) -> String {
        let o = self.output();
        let err = stderr(&o);
        assert!(
            !o.status.success(),
            "expected a failure, got success: {err}"
        );
        assert!(!err.contains("panicked"), "panicked: {err}");
        assert_eq!(err.trim().lines().count(), 1, "expected one line: {err}");
        assert!(err.contains(what), "the error should name {what}: {err}");
        err
    }
}

/// A process's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
