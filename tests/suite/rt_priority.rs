//! `--rt-priority`: granted where permitted, and refused plainly (typed error, text naming
//! EPERM and the limit) where not. The refusal is tested in a child process of this test
//! binary running as an unprivileged user with RLIMIT_RTPRIO 0.

use std::os::unix::process::CommandExt;

use hillsim::rt::{current_policy, request_realtime, RtError};

const CHILD_ENV: &str = "HILLSIM_RT_PRIORITY_CHILD";

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

/// Lowers RLIMIT_RTPRIO to 0 (always allowed), so SCHED_FIFO needs CAP_SYS_NICE.
fn drop_rtprio_limit() {
    let lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: valid pointer to a local.
    assert_eq!(unsafe { libc::setrlimit(libc::RLIMIT_RTPRIO, &lim) }, 0);
}

fn assert_refused(result: Result<(), RtError>) {
    let err = result.expect_err("SCHED_FIFO must be refused without privilege");
    assert!(
        matches!(err, RtError::SchedulerNotPermitted { priority: 80, .. }),
        "{err:?}"
    );
    assert!(err.is_not_permitted());
    let text = err.to_string();
    for needle in [
        "--rt-priority 80",
        "not permitted",
        "EPERM",
        "RLIMIT_RTPRIO is 0",
    ] {
        assert!(text.contains(needle), "{needle:?} missing from: {text}");
    }
    assert_ne!(current_policy().0, libc::SCHED_FIFO, "policy unchanged");
}

#[test]
fn refusal_is_reported_as_not_permitted() {
    if std::env::var_os(CHILD_ENV).is_some() {
        // The child: unprivileged, with no real-time limit.
        drop_rtprio_limit();
        assert_refused(request_realtime(80));
        return;
    }
    if !is_root() {
        // Already unprivileged: test here, in a thread of our own.
        std::thread::spawn(|| {
            drop_rtprio_limit();
            assert_refused(request_realtime(80));
        })
        .join()
        .unwrap();
        return;
    }
    // A copy of this test binary that the unprivileged user can execute wherever the build
    // directory is (CI clones into folders only root may enter).
    let exe =
        std::env::temp_dir().join(format!("hillsim-rt-priority-child-{}", std::process::id()));
    std::fs::copy(std::env::current_exe().unwrap(), &exe).expect("copy the test binary");
    std::fs::set_permissions(&exe, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let out = crate::child::command(&exe, module_path!(), "refusal_is_reported_as_not_permitted")
        .env(CHILD_ENV, "1")
        .current_dir("/")
        .uid(65534)
        .gid(65534)
        .output();
    let _ = std::fs::remove_file(&exe);
    crate::child::assert_passed(&out.expect("run the test binary as nobody"));
}

#[test]
fn granted_where_permitted() {
    if !is_root() {
        crate::resources::missing(
            "granted_where_permitted",
            "SCHED_FIFO granted",
            "not root (CI runs as root)",
        );
        return;
    }
    std::thread::spawn(|| {
        request_realtime(10).expect("root may use SCHED_FIFO and mlockall");
        assert_eq!(current_policy(), (libc::SCHED_FIFO, 10));
    })
    .join()
    .unwrap();
    // SCHED_FIFO is per thread: this one is untouched.
    assert_ne!(current_policy().0, libc::SCHED_FIFO);
}

#[test]
fn out_of_range_priority_is_refused_with_the_range() {
    let err = request_realtime(100).unwrap_err();
    assert_eq!(
        err,
        RtError::PriorityOutOfRange {
            priority: 100,
            min: 1,
            max: 99
        }
    );
    assert!(err.to_string().contains("1..=99"), "{err}");
    assert!(!err.is_not_permitted());
}
