//! `--rt-priority N`: SCHED_FIFO for the calling thread and locked memory for the process.
//!
//! Owns [`request_realtime`], its typed [`RtError`] and [`current_policy`]. It must not decide
//! what happens when the request is refused: it says plainly why (EPERM, the limit that
//! applies, and what to change) and the caller warns or stops. Uses libc directly only where
//! nix has no binding (`sched_get_priority_min/max`, `pthread_setschedparam`,
//! `pthread_getschedparam`) and nix for `mlockall` and `getrlimit`.

use nix::errno::Errno;
use nix::sys::mman::{mlockall, MlockAllFlags};
use nix::sys::resource::{getrlimit, Resource};

/// Why the real-time request was not granted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RtError {
    /// The priority is outside what SCHED_FIFO accepts.
    #[error("--rt-priority {priority}: SCHED_FIFO priorities are {min}..={max}")]
    PriorityOutOfRange {
        /// Asked for.
        priority: i32,
        /// Lowest SCHED_FIFO priority.
        min: i32,
        /// Highest SCHED_FIFO priority.
        max: i32,
    },
    /// EPERM from `pthread_setschedparam(SCHED_FIFO)`.
    #[error(
        "--rt-priority {priority}: not permitted to use SCHED_FIFO (EPERM; RLIMIT_RTPRIO is \
         {rlimit}); run as root, give the binary CAP_SYS_NICE (setcap cap_sys_nice+ep) or raise \
         `ulimit -r` to {priority}; the physics thread runs at normal priority, so ticks may be late"
    )]
    SchedulerNotPermitted {
        /// Asked for.
        priority: i32,
        /// The soft RLIMIT_RTPRIO in force, as text ("0", "unlimited").
        rlimit: String,
    },
    /// Another error from `pthread_setschedparam`.
    #[error("--rt-priority {priority}: pthread_setschedparam(SCHED_FIFO) failed: {errno}")]
    Scheduler {
        /// Asked for.
        priority: i32,
        /// The error.
        errno: Errno,
    },
    /// `mlockall` refused (EPERM) or over the limit (ENOMEM). SCHED_FIFO was granted.
    #[error(
        "--rt-priority {priority}: SCHED_FIFO granted, but mlockall(MCL_CURRENT|MCL_FUTURE) \
         failed ({errno}; RLIMIT_MEMLOCK is {rlimit}); give CAP_IPC_LOCK or raise `ulimit -l`; \
         memory is not locked, so a page fault can delay a tick"
    )]
    MemoryLock {
        /// Asked for.
        priority: i32,
        /// The error.
        errno: Errno,
        /// The soft RLIMIT_MEMLOCK in force [bytes], as text.
        rlimit: String,
    },
}

impl RtError {
    /// True when the cause is a missing permission or limit (rather than a bad argument).
    pub fn is_not_permitted(&self) -> bool {
        matches!(
            self,
            RtError::SchedulerNotPermitted { .. } | RtError::MemoryLock { .. }
        )
    }
}

/// Puts the calling thread on SCHED_FIFO at `priority`, then locks all current and future
/// memory of the process (`mlockall(MCL_CURRENT | MCL_FUTURE)`), so that neither other
/// processes nor page faults delay it. Call it on the physics thread itself.
///
/// On a refusal nothing is changed silently: the error says which part failed and why. If
/// SCHED_FIFO is granted and the memory lock is not, the thread stays on SCHED_FIFO and
/// [`RtError::MemoryLock`] says so.
pub fn request_realtime(priority: i32) -> Result<(), RtError> {
    // SAFETY: sched_get_priority_min/max take a policy by value and touch no memory; nix has
    // no binding for them.
    let (min, max) = unsafe {
        (
            libc::sched_get_priority_min(libc::SCHED_FIFO),
            libc::sched_get_priority_max(libc::SCHED_FIFO),
        )
    };
    if priority < min || priority > max {
        return Err(RtError::PriorityOutOfRange { priority, min, max });
    }
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `pthread_self()` is the calling thread; `param` is a valid sched_param that
    // lives across the call, which only reads it. nix has no binding for pthread_setschedparam.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if rc != 0 {
        let errno = Errno::from_raw(rc);
        return Err(if errno == Errno::EPERM {
            RtError::SchedulerNotPermitted {
                priority,
                rlimit: soft_limit(Resource::RLIMIT_RTPRIO),
            }
        } else {
            RtError::Scheduler { priority, errno }
        });
    }
    mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE).map_err(|errno| {
        RtError::MemoryLock {
            priority,
            errno,
            rlimit: soft_limit(Resource::RLIMIT_MEMLOCK),
        }
    })
}

/// The calling thread's scheduling policy and priority, e.g. `(libc::SCHED_FIFO, 80)`.
pub fn current_policy() -> (i32, i32) {
    let mut policy = 0;
    let mut param = libc::sched_param { sched_priority: 0 };
    // SAFETY: `policy` and `param` are valid, writable out-pointers for the duration of the
    // call; `pthread_self()` is the calling thread. nix has no binding for it.
    unsafe { libc::pthread_getschedparam(libc::pthread_self(), &mut policy, &mut param) };
    (policy, param.sched_priority)
}

/// The soft limit of `resource` as text.
fn soft_limit(resource: Resource) -> String {
    match getrlimit(resource) {
        Err(_) => "unknown".into(),
        Ok((soft, _)) if soft == libc::RLIM_INFINITY => "unlimited".into(),
        Ok((soft, _)) => soft.to_string(),
    }
}
