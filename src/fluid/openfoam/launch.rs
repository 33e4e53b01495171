//! Starting the solver process and keeping hold of it: its own process group (so that mpirun and
//! every rank go together), its output in a log file, its exit status and last log lines for the
//! error when it stops early, and a kill + reap when cfddem is done with it or fails.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// OpenFOAM's installation on Debian (package openfoam): the solver's environment needs it.
pub const WM_PROJECT_DIR: &str = "/usr/share/openfoam";

#[derive(Clone, Debug)]
pub struct Launch {
    /// The solver's command line: the program, then its arguments.
    pub command: Vec<String>,
    pub working_dir: PathBuf,
    /// MPI ranks. 1 runs the command directly; N > 1 runs
    /// `mpirun --allow-run-as-root -np N -x WM_PROJECT_DIR -x CFDDEM_RUN_ID -x CFDDEM_TIMEOUT <command> -parallel`.
    pub np: usize,
    /// With `np` = 1: how many ranks the command runs by itself (the transport test peer's
    /// threads); 1 for a real solver.
    pub ranks_per_process: usize,
    /// The solver's stdout and stderr, relative to `working_dir`.
    pub log: PathBuf,
    /// Extra environment.
    pub env: Vec<(String, String)>,
}

impl Launch {
    pub fn new(command: Vec<String>, working_dir: impl Into<PathBuf>) -> Self {
        Launch {
            command,
            working_dir: working_dir.into(),
            np: 1,
            ranks_per_process: 1,
            log: PathBuf::from("log.cfddemFoam"),
            env: Vec::new(),
        }
    }

    /// The solver ranks cfddem will talk to.
    pub fn ranks(&self) -> usize {
        if self.np > 1 {
            self.np
        } else {
            self.ranks_per_process.max(1)
        }
    }

    /// The program and arguments actually run.
    pub fn argv(&self) -> Vec<String> {
        if self.np <= 1 {
            return self.command.clone();
        }
        let mut v: Vec<String> = ["mpirun", "--allow-run-as-root", "-np"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.push(self.np.to_string());
        for var in ["WM_PROJECT_DIR", "CFDDEM_RUN_ID", "CFDDEM_TIMEOUT"] {
            v.push("-x".into());
            v.push(var.into());
        }
        v.extend(self.command.iter().cloned());
        v.push("-parallel".into());
        v
    }
}

pub struct SolverProcess {
    child: Child,
    /// "cfddemFoam (pid 1234)".
    label: String,
    log: PathBuf,
    status: Option<ExitStatus>,
}

impl SolverProcess {
    pub fn spawn(launch: &Launch, run_id: &str, timeout: Duration) -> Result<Self, String> {
        let argv = launch.argv();
        let Some(program) = argv.first() else {
            return Err("the solver command is empty".into());
        };
        let log = launch.working_dir.join(&launch.log);
        let out = File::create(&log).map_err(|e| format!("cannot create the solver log {}: {e}", log.display()))?;
        let err = out
            .try_clone()
            .map_err(|e| format!("cannot share the solver log: {e}"))?;
        let mut cmd = Command::new(program);
        cmd.args(&argv[1..])
            .current_dir(&launch.working_dir)
            .env("WM_PROJECT_DIR", WM_PROJECT_DIR)
            .env("CFDDEM_RUN_ID", run_id)
            .env("CFDDEM_TIMEOUT", format!("{}", timeout.as_secs_f64()))
            .envs(launch.env.iter().map(|(k, v)| (k, v)))
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err);
        // Its own process group: one signal reaches mpirun and all ranks, and a Ctrl-C at the
        // terminal goes to cfddem, which then stops the solver itself.
        std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
        // Nothing but stdin, stdout and stderr crosses to the solver: iceoryx2 opens its files
        // (cfddem's node, monitor lock, port tags, shared memory) without O_CLOEXEC, and
        // cfddemFoam, mpirun and every rank would hold them for their whole life (cfddem's
        // node would show in the solver's /proc/<pid>/fd).
        // SAFETY: pre_exec runs in the forked child before exec; close_range is a plain,
        // async-signal-safe syscall. Where it is missing (Linux < 5.11) it fails and changes nothing.
        unsafe {
            std::os::unix::process::CommandExt::pre_exec(&mut cmd, || {
                libc::syscall(libc::SYS_close_range, 3u32, u32::MAX, libc::CLOSE_RANGE_CLOEXEC);
                Ok(())
            });
        }
        let child = cmd.spawn().map_err(|e| {
            format!(
                "cannot start the solver `{}` in {}: {e}",
                argv.join(" "),
                launch.working_dir.display()
            )
        })?;
        let name = Path::new(program)
            .file_name()
            .map_or(program.clone(), |n| n.to_string_lossy().into_owned());
        Ok(SolverProcess {
            label: format!("{name} (pid {})", child.id()),
            child,
            log,
            status: None,
        })
    }

    pub fn label(&self) -> &str {
        &self.label
    }

    /// Its pid, also its process group id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn log_path(&self) -> &Path {
        &self.log
    }

    /// The exit status, if it has exited (reaped once).
    pub fn exited(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.child.try_wait().ok().flatten();
        }
        self.status
    }

    /// Err with the exit status and the log's last lines if the solver is no longer running.
    pub fn check(&mut self) -> Result<(), String> {
        match self.exited() {
            None => Ok(()),
            Some(s) => Err(self.exit_message(s)),
        }
    }

    pub fn exit_message(&self, status: ExitStatus) -> String {
        format!(
            "the solver {} exited early with {}; last lines of {}:\n{}",
            self.label,
            describe(status),
            self.log.display(),
            tail(&self.log, 20)
        )
    }

    /// Waits up to `limit` for it to exit by itself.
    pub fn wait_exit(&mut self, limit: Duration) -> Option<ExitStatus> {
        let t0 = Instant::now();
        loop {
            if let Some(s) = self.exited() {
                return Some(s);
            }
            if t0.elapsed() >= limit {
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// SIGKILL to the whole process group, then reap.
    pub fn kill(&mut self) {
        if self.exited().is_none() {
            // SAFETY: plain syscall; the group id is the child's pid (process_group(0)).
            unsafe {
                libc::kill(-(self.child.id() as i32), libc::SIGKILL);
            }
            let _ = self.child.kill();
            self.status = self.child.wait().ok();
        } else {
            // The leader is gone; ranks of its group may not be.
            // SAFETY: as above.
            unsafe {
                libc::kill(-(self.child.id() as i32), libc::SIGKILL);
            }
        }
    }

    /// SIGSTOP / SIGCONT etc. to the whole group (tests).
    pub fn signal(&self, sig: i32) {
        // SAFETY: as above.
        unsafe {
            libc::kill(-(self.child.id() as i32), sig);
        }
    }
}

impl Drop for SolverProcess {
    fn drop(&mut self) {
        self.kill();
    }
}

pub fn describe(s: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (s.code(), s.signal()) {
        (Some(c), _) => format!("exit status {c}"),
        (None, Some(sig)) => format!(
            "signal {sig}{}",
            signal_name(sig).map_or(String::new(), |n| format!(" ({n})"))
        ),
        _ => format!("{s}"),
    }
}

fn signal_name(sig: i32) -> Option<&'static str> {
    Some(match sig {
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGINT => "SIGINT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        _ => return None,
    })
}

/// The last `lines` lines of a file (reads at most its last 64 kB).
pub fn tail(path: &Path, lines: usize) -> String {
    let Ok(mut f) = File::open(path) else {
        return "  (no log)".into();
    };
    let len = f.metadata().map_or(0, |m| m.len());
    let _ = f.seek(SeekFrom::Start(len.saturating_sub(65536)));
    let mut s = String::new();
    let mut buf = Vec::new();
    let _ = f.read_to_end(&mut buf);
    s.push_str(&String::from_utf8_lossy(&buf));
    let all: Vec<&str> = s.lines().collect();
    let start = all.len().saturating_sub(lines);
    if all.is_empty() {
        return "  (the log is empty)".into();
    }
    all[start..]
        .iter()
        .map(|l| format!("  {l}"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mpirun_command_line() {
        let mut l = Launch::new(vec!["cfddemFoam".into(), "-case".into(), "c".into()], ".");
        assert_eq!(l.argv(), vec!["cfddemFoam", "-case", "c"]);
        assert_eq!(l.ranks(), 1);
        l.np = 2;
        assert_eq!(
            l.argv().join(" "),
            "mpirun --allow-run-as-root -np 2 -x WM_PROJECT_DIR -x CFDDEM_RUN_ID -x CFDDEM_TIMEOUT cfddemFoam -case c -parallel"
        );
        assert_eq!(l.ranks(), 2);
    }
}
