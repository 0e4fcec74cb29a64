//! Tests that need something a machine may lack (the shared DBC corpus beside the repository, a
//! font, root, a kernel without SocketCAN): what they do when it is missing.
//!
//! Without the resource a test says so loudly and passes: the line is written to the process's
//! standard error directly, past libtest's capture (which swallows `eprintln!` of a passing
//! test), so it shows in every run. With `HILLSIM_REQUIRE_RESOURCES=1` (CI sets it) a missing
//! resource fails the test instead, naming what was missing. The SocketCAN tests have their own
//! switch, `HILLSIM_REQUIRE_VCAN`, since only the virtual machine has a vcan0.

use std::io::Write;

/// The environment variable that turns every skip for want of a resource into a failure.
pub const REQUIRE_ENV: &str = "HILLSIM_REQUIRE_RESOURCES";

/// Whether missing resources must fail the tests (`HILLSIM_REQUIRE_RESOURCES=1`).
pub fn required() -> bool {
    std::env::var(REQUIRE_ENV).is_ok_and(|v| v == "1")
}

/// Test `test` cannot run `what` for want of `resource`: a loud SKIPPED line, or (when
/// resources are required) a failure.
pub fn missing(test: &str, what: &str, resource: &str) {
    if required() {
        panic!("{test}: {what} cannot run: {resource}, but {REQUIRE_ENV}=1");
    }
    loud(&format!(
        "SKIPPED {test}: {what} did not run: {resource} (set {REQUIRE_ENV}=1 to make this a failure)"
    ));
}

/// Writes a line to standard error past libtest's output capture.
pub fn loud(line: &str) {
    let _ = writeln!(std::io::stderr(), "{line}");
}

#[test]
fn a_missing_resource_fails_when_resources_are_required() {
    // In a child process with the switch set: `missing` must panic there.
    if std::env::var_os("HILLSIM_RESOURCES_CHILD").is_some() {
        missing("child", "this check", "nothing, on purpose");
        return;
    }
    let exe = std::env::current_exe().unwrap();
    let out = crate::child::command(
        &exe,
        module_path!(),
        "a_missing_resource_fails_when_resources_are_required",
    )
    .env("HILLSIM_RESOURCES_CHILD", "1")
    .env(REQUIRE_ENV, "1")
    .output()
    .unwrap();
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!out.status.success(), "the child passed:\n{said}");
    assert!(
        said.contains("nothing, on purpose, but HILLSIM_REQUIRE_RESOURCES=1"),
        "{said}"
    );
    // Without the switch the same call passes and says SKIPPED on stderr, uncaptured.
    let out = crate::child::command(
        &exe,
        module_path!(),
        "a_missing_resource_fails_when_resources_are_required",
    )
    .env("HILLSIM_RESOURCES_CHILD", "1")
    .env_remove(REQUIRE_ENV)
    .output()
    .unwrap();
    crate::child::assert_passed(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("SKIPPED child: this check did not run"),
        "{stderr}"
    );
}
