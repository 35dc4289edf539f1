//! One child process: spawned in its own process group (so a Ctrl-C in the terminal reaches
//! only `sg launch`, which then stops the set in order), stdout and stderr re-printed line by
//! line as `[label] …` on the launcher's stderr by two reader threads, its "ready" line
//! reported over a channel, signalled with `kill(1)`, reaped with `try_wait`.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read, Write as _};
use std::os::unix::process::{CommandExt as _, ExitStatusExt as _};
use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::sync::mpsc::Sender;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use super::escalation::Signal;

/// Lines kept per child for error messages.
const TAIL_LINES: usize = 8;

/// A child's line that matters to the supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadyEvent {
    /// The slot of the process set.
    pub slot: usize,
    /// Which start of that slot (restarts count up).
    pub generation: u32,
}

/// A running child.
#[derive(Debug)]
pub struct Child {
    child: std::process::Child,
    generation: u32,
    tail: Arc<Mutex<VecDeque<String>>>,
    readers: Vec<JoinHandle<()>>,
}

/// Writes one prefixed line to the launcher's stderr (never panics on a closed stderr).
pub fn log_line(label: &str, line: &str) {
    let _ = writeln!(std::io::stderr().lock(), "[{label}] {line}");
}

fn reader(
    stream: impl Read + Send + 'static,
    label: &'static str,
    ready: Option<(String, Sender<ReadyEvent>, ReadyEvent)>,
    tail: Arc<Mutex<VecDeque<String>>>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let mut ready = ready;
        for line in BufReader::new(stream).lines().map_while(Result::ok) {
            log_line(label, &line);
            if let Some((prefix, tx, event)) = &ready
                && line.starts_with(prefix.as_str())
            {
                let _ = tx.send(*event);
                ready = None;
            }
            if let Ok(mut t) = tail.lock() {
                if t.len() == TAIL_LINES {
                    t.pop_front();
                }
                t.push_back(line);
            }
        }
    })
}

impl Child {
    /// Spawns `program args` with stdin closed, in a new process group, its output re-printed
    /// under `label`; the first stderr line starting with `ready_prefix` sends `event`.
    ///
    /// # Errors
    ///
    /// The spawn error.
    pub fn spawn(
        program: &Path,
        args: &[std::ffi::OsString],
        label: &'static str,
        ready_prefix: &str,
        ready_tx: Sender<ReadyEvent>,
        event: ReadyEvent,
    ) -> std::io::Result<Self> {
        let mut child = Command::new(program)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0)
            .spawn()?;
        let tail = Arc::new(Mutex::new(VecDeque::new()));
        let mut readers = Vec::new();
        if let Some(out) = child.stdout.take() {
            readers.push(reader(out, label, None, Arc::clone(&tail)));
        }
        if let Some(err) = child.stderr.take() {
            readers.push(reader(
                err,
                label,
                Some((ready_prefix.to_owned(), ready_tx, event)),
                Arc::clone(&tail),
            ));
        }
        Ok(Self {
            child,
            generation: event.generation,
            tail,
            readers,
        })
    }

    /// The process id.
    #[must_use]
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Which start of its slot this is.
    #[must_use]
    pub fn generation(&self) -> u32 {
        self.generation
    }

    /// Reaps the child if it has exited.
    pub fn try_wait(&mut self) -> Option<ExitStatus> {
        match self.child.try_wait() {
            Ok(status) => status,
            // ECHILD cannot happen for our own unreaped child; treat it as gone.
            Err(_) => Some(ExitStatus::from_raw(0)),
        }
    }

    /// Sends `signal`: SIGKILL through std, the others with `kill(1)`. The child is not reaped
    /// yet, so its pid still names it.
    pub fn signal(&mut self, signal: Signal) {
        if signal == Signal::Kill {
            let _ = self.child.kill();
            return;
        }
        let _ = Command::new("kill")
            .arg(format!("-{}", signal.name()))
            .arg(self.pid().to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
    }

    /// The child's last output lines.
    #[must_use]
    pub fn tail(&self) -> Vec<String> {
        self.tail
            .lock()
            .map(|t| t.iter().cloned().collect())
            .unwrap_or_default()
    }

    /// Whether both reader threads have seen the end of their stream.
    #[must_use]
    pub fn output_done(&self) -> bool {
        self.readers.iter().all(JoinHandle::is_finished)
    }

    /// The child's last output lines once its streams have ended (at most `timeout` after its
    /// exit): the exit is reaped before the reader threads have read its last lines, and an
    /// error message is what a failed start must show.
    #[must_use]
    pub fn final_tail(&self, timeout: std::time::Duration) -> Vec<String> {
        let start = std::time::Instant::now();
        while !self.output_done() && start.elapsed() < timeout {
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        self.tail()
    }
}

/// "exit status 1", "killed by SIGKILL", "exited cleanly".
#[must_use]
pub fn describe_exit(status: ExitStatus) -> String {
    if let Some(code) = status.code() {
        if code == 0 {
            "exited cleanly".to_owned()
        } else {
            format!("exit status {code}")
        }
    } else if let Some(signal) = status.signal() {
        let name = match signal {
            1 => "SIGHUP",
            2 => "SIGINT",
            6 => "SIGABRT",
            9 => "SIGKILL",
            11 => "SIGSEGV",
            15 => "SIGTERM",
            _ => "",
        };
        if name.is_empty() {
            format!("killed by signal {signal}")
        } else {
            format!("killed by {name}")
        }
    } else {
        format!("{status}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exits_are_described() {
        assert_eq!(describe_exit(ExitStatus::from_raw(0)), "exited cleanly");
        assert_eq!(describe_exit(ExitStatus::from_raw(1 << 8)), "exit status 1");
        assert_eq!(describe_exit(ExitStatus::from_raw(9)), "killed by SIGKILL");
        assert_eq!(
            describe_exit(ExitStatus::from_raw(40)),
            "killed by signal 40"
        );
    }
}
