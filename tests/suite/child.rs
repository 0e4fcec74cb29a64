//! Running one test of this binary alone in a child process: for tests that change
//! process-wide state (an environment variable read once per process, resource limits, the
//! user id), which the other tests of the one test binary must not see.

use std::process::{Command, Output};

/// The full libtest name of test `name` in the module whose `module_path!()` is `module`
/// (libtest names leave out the crate's name).
pub fn test_name(module: &str, name: &str) -> String {
    let module = module.split_once("::").map_or("", |(_, rest)| rest);
    if module.is_empty() {
        name.to_string()
    } else {
        format!("{module}::{name}")
    }
}

/// A command that runs exactly that one test of `exe` (this binary or a copy of it).
pub fn command(exe: &std::path::Path, module: &str, name: &str) -> Command {
    let mut cmd = Command::new(exe);
    cmd.args([
        "--exact",
        &test_name(module, name),
        "--nocapture",
        "--test-threads=1",
    ]);
    cmd
}

/// Asserts that the child ran its one test and it passed.
pub fn assert_passed(out: &Output) {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "child failed:\n{stdout}\n{stderr}");
    assert!(
        stdout.contains("1 passed"),
        "child ran no test:\n{stdout}\n{stderr}"
    );
}
