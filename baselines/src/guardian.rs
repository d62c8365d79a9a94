//! Containment of an external agent's whole process tree (`docs/agents.md#processes`): whatever
//! the command's shape (a shim that forks, `cd … &&`, a wrapper script, workers, a daemon that
//! double-forks or calls `setsid`), every process it starts ends when the agent is dropped or
//! when the harness (or the Python interpreter holding the agent) dies by any means, SIGKILL
//! included.
//!
//! How, on Linux: the spawned child is a **guardian** that never execs. It marks itself a child
//! subreaper (`PR_SET_CHILD_SUBREAPER`), so every orphan of the tree is re-parented to it rather
//! than to init, forks the command's process, and then waits on a **lifeline**: the read end of a
//! pipe whose only write end the agent holds (close-on-exec, so no agent process inherits it).
//! The kernel closes that end when the holder's process ends, however it ends, so the guardian
//! reads EOF and kills the tree: the command's process group, then its own children round after
//! round (each kill re-parents the victim's children to it) until it has none. When the command
//! itself exits first, the guardian kills what it left and exits with the same status.
//!
//! Why not the alternatives: `PR_SET_PDEATHSIG` is not inherited across a fork and fires when the
//! spawning *thread* ends; signal handlers cannot run on SIGKILL and would take over a host's own
//! signals (Python's Ctrl-C); a cgroup or a PID namespace needs privileges a user often lacks.
//!
//! The guardian runs between `fork` and what would have been `exec` in a process forked from a
//! multi-threaded one, so it calls only async-signal-safe functions: raw syscalls, stack buffers,
//! no allocation, no locks.

use std::io;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command};

/// The agent's end of the lifeline: dropping it (or the process ending) ends the tree.
pub struct Lifeline(#[allow(dead_code)] OwnedFd);

/// Starts `cmd` under a guardian (see the module docs). The `Child` is the guardian: waiting on it
/// returns the command's own exit status, once the rest of its tree is gone.
pub fn spawn(cmd: &mut Command) -> io::Result<(Child, Lifeline)> {
    let mut fds = [0 as RawFd; 2];
    // SAFETY: pipe2 fills two descriptors we then own.
    if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) } != 0 {
        return Err(io::Error::last_os_error());
    }
    // SAFETY: both descriptors were just created and are owned here only.
    let (read, write) = unsafe { (OwnedFd::from_raw_fd(fds[0]), OwnedFd::from_raw_fd(fds[1])) };
    let read_fd = read.as_raw_fd();
    // The guardian leads its own process group, out of reach of the terminal's Ctrl-C.
    cmd.process_group(0);
    // SAFETY: the closure runs in the forked child and calls only async-signal-safe functions.
    unsafe {
        cmd.pre_exec(move || {
            if libc::prctl(libc::PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) != 0 {
                return Err(io::Error::last_os_error());
            }
            let guardian = libc::getpid();
            match libc::fork() {
                -1 => Err(io::Error::last_os_error()),
                0 => {
                    // The command's process: its own group, dead with the guardian.
                    libc::setpgid(0, 0);
                    libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL, 0, 0, 0);
                    if libc::getppid() != guardian {
                        libc::_exit(127);
                    }
                    libc::close(read_fd);
                    Ok(())
                }
                agent => guard(agent, read_fd),
            }
        });
    }
    let child = cmd.spawn()?;
    // Only the guardian reads the lifeline.
    drop(read);
    Ok((child, Lifeline(write)))
}

/// The guardian's life: wait for the lifeline to break or the command to end, then end the tree.
unsafe fn guard(agent: libc::pid_t, lifeline: RawFd) -> ! {
    unsafe {
        // The agent's stdin and stdout are the agent's: EOF on them must mean the command ended.
        libc::close(0);
        libc::close(1);
        close_all_but(lifeline);
        // Only the lifeline, the command's end or SIGKILL end the guardian: the signals that would
        // kill it first (and leave the tree) end the tree instead.
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for s in [
            libc::SIGTERM,
            libc::SIGINT,
            libc::SIGHUP,
            libc::SIGQUIT,
            libc::SIGPIPE,
        ] {
            libc::sigaddset(&mut set, s);
        }
        libc::sigprocmask(libc::SIG_BLOCK, &set, std::ptr::null_mut());
        let mut status: Option<libc::c_int> = None;
        loop {
            let mut p = libc::pollfd {
                fd: lifeline,
                events: libc::POLLIN,
                revents: 0,
            };
            if libc::poll(&mut p, 1, 20) > 0 && p.revents != 0 {
                break;
            }
            let zero = libc::timespec {
                tv_sec: 0,
                tv_nsec: 0,
            };
            if libc::sigtimedwait(&set, std::ptr::null_mut(), &zero) > 0 {
                break;
            }
            if reap(agent, &mut status).agent_done {
                break;
            }
        }
        end_tree(agent, &mut status);
        match status {
            Some(s) if libc::WIFSIGNALED(s) => {
                let sig = libc::WTERMSIG(s);
                libc::signal(sig, libc::SIG_DFL);
                let mut one: libc::sigset_t = std::mem::zeroed();
                libc::sigemptyset(&mut one);
                libc::sigaddset(&mut one, sig);
                libc::sigprocmask(libc::SIG_UNBLOCK, &one, std::ptr::null_mut());
                libc::kill(libc::getpid(), sig);
                libc::_exit(128 + sig)
            }
            Some(s) if libc::WIFEXITED(s) => libc::_exit(libc::WEXITSTATUS(s)),
            _ => libc::_exit(0),
        }
    }
}

/// What [`reap`] found.
struct Reaped {
    /// The command's process has ended (its status kept).
    agent_done: bool,
    /// The guardian has no children left at all.
    none_left: bool,
}

/// Reaps every finished child without blocking, keeping the command's status in `status`.
unsafe fn reap(agent: libc::pid_t, status: &mut Option<libc::c_int>) -> Reaped {
    loop {
        let mut s = 0;
        let pid = unsafe { libc::waitpid(-1, &mut s, libc::WNOHANG) };
        if pid <= 0 {
            let none_left = pid == -1 && unsafe { *libc::__errno_location() } == libc::ECHILD;
            return Reaped {
                agent_done: status.is_some(),
                none_left,
            };
        }
        if pid == agent {
            *status = Some(s);
        }
    }
}

/// Kills the command's group and every child of the guardian, round after round, until the
/// guardian has no children left (bounded: a process stuck in the kernel is left after 10 s).
unsafe fn end_tree(agent: libc::pid_t, status: &mut Option<libc::c_int>) {
    unsafe {
        let me = libc::getpid();
        for _ in 0..2000 {
            libc::kill(-agent, libc::SIGKILL);
            for_each_child(me, |pid| {
                libc::kill(pid, libc::SIGKILL);
            });
            if reap(agent, status).none_left {
                return;
            }
            let nap = libc::timespec {
                tv_sec: 0,
                tv_nsec: 5_000_000,
            };
            libc::nanosleep(&nap, std::ptr::null_mut());
        }
    }
}

/// Closes every descriptor from 3 up except `keep`.
unsafe fn close_all_but(keep: RawFd) {
    unsafe {
        let ranges = [(3, keep - 1), (keep + 1, libc::c_int::MAX)];
        for (lo, hi) in ranges {
            if lo > hi {
                continue;
            }
            let r = libc::syscall(libc::SYS_close_range, lo as u32, hi as u32, 0u32);
            if r != 0 {
                // Kernels before 5.9: one by one, up to the descriptor limit.
                let max = libc::sysconf(libc::_SC_OPEN_MAX).clamp(256, 1 << 16) as libc::c_int;
                for fd in lo..=hi.min(max) {
                    libc::close(fd);
                }
            }
        }
    }
}

/// Calls `f` with the pid of every process whose parent is `parent`, from a scan of `/proc` (the
/// kernel's per-task `children` list is an optional feature).
unsafe fn for_each_child(parent: libc::pid_t, mut f: impl FnMut(libc::pid_t)) {
    unsafe {
        let dir = libc::open(
            c"/proc".as_ptr(),
            libc::O_RDONLY | libc::O_DIRECTORY | libc::O_CLOEXEC,
        );
        if dir < 0 {
            return;
        }
        let mut buf = [0u8; 4096];
        loop {
            let n = libc::syscall(libc::SYS_getdents64, dir, buf.as_mut_ptr(), buf.len());
            if n <= 0 {
                break;
            }
            let mut off = 0usize;
            while off < n as usize {
                // struct linux_dirent64: u64 ino, i64 off, u16 reclen, u8 type, name.
                let reclen = u16::from_ne_bytes([buf[off + 16], buf[off + 17]]) as usize;
                let name = &buf[off + 19..off + reclen];
                if let Some(pid) = parse_pid(name)
                    && parent_of(pid) == Some(parent)
                {
                    f(pid);
                }
                off += reclen;
            }
        }
        libc::close(dir);
    }
}

/// The decimal pid a NUL-terminated `/proc` entry name spells, if it is one.
fn parse_pid(name: &[u8]) -> Option<libc::pid_t> {
    let mut pid: libc::pid_t = 0;
    let mut digits = 0;
    for &b in name {
        match b {
            0 => break,
            b'0'..=b'9' => {
                pid = pid
                    .checked_mul(10)?
                    .checked_add((b - b'0') as libc::pid_t)?;
                digits += 1;
            }
            _ => return None,
        }
    }
    (digits > 0).then_some(pid)
}

/// The parent pid in `/proc/PID/stat` (the field after the state, which follows the last `)`).
unsafe fn parent_of(pid: libc::pid_t) -> Option<libc::pid_t> {
    let mut path = [0u8; 32];
    let mut len = 0;
    for &b in b"/proc/" {
        path[len] = b;
        len += 1;
    }
    let mut digits = [0u8; 12];
    let (mut n, mut k) = (pid, 0);
    loop {
        digits[k] = b'0' + (n % 10) as u8;
        k += 1;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    while k > 0 {
        k -= 1;
        path[len] = digits[k];
        len += 1;
    }
    for &b in b"/stat\0" {
        path[len] = b;
        len += 1;
    }
    let mut buf = [0u8; 512];
    let got = unsafe {
        let fd = libc::open(path.as_ptr().cast(), libc::O_RDONLY | libc::O_CLOEXEC);
        if fd < 0 {
            return None;
        }
        let got = libc::read(fd, buf.as_mut_ptr().cast(), buf.len());
        libc::close(fd);
        got
    };
    if got <= 0 {
        return None;
    }
    let stat = &buf[..got as usize];
    let close = stat.iter().rposition(|&b| b == b')')?;
    // ") S PPID ..."
    let rest = stat.get(close + 4..)?;
    let end = rest.iter().position(|&b| b == b' ')?;
    parse_pid(&rest[..end])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proc_names_and_stat_lines_parse() {
        assert_eq!(parse_pid(b"1234\0\0"), Some(1234));
        assert_eq!(parse_pid(b"self\0"), None);
        assert_eq!(parse_pid(b"\0"), None);
        assert_eq!(parse_pid(b"99999999999999\0"), None);
        // SAFETY: reads /proc only.
        let me = unsafe { parent_of(std::process::id() as libc::pid_t) };
        // SAFETY: plain syscall.
        assert_eq!(me, Some(unsafe { libc::getppid() }));
        let mut seen = false;
        // SAFETY: reads /proc only.
        unsafe {
            for_each_child(libc::getppid(), |p| {
                seen |= p == std::process::id() as libc::pid_t
            })
        };
        assert!(seen, "this process is a child of its parent");
    }
}
