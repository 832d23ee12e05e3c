//! Helpers for the end-to-end tests: where the `wia` binary and the Python peers are, and
//! child processes whose JSON lines the tests wait on.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

/// The repository root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// The Python of the test environment that `scripts/setup-test-env.sh` makes.
pub fn python() -> PathBuf {
    let p = repo_root().join(".venv/bin/python");
    assert!(
        p.exists(),
        "no test Python at {}; run scripts/setup-test-env.sh first",
        p.display()
    );
    p
}

/// A Python peer script from tests/python.
pub fn peer_script(name: &str) -> PathBuf {
    repo_root().join("tests/python").join(name)
}

/// The `wia` binary of the same build as this test.
pub fn wia() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    // target/<profile>/deps/<test> → target/<profile>/wia
    let bin = exe
        .parent()
        .and_then(|d| d.parent())
        .map(|d| d.join("wia"))
        .expect("target directory");
    assert!(
        bin.exists(),
        "no wia binary at {}; build the workspace (cargo build --release) first",
        bin.display()
    );
    bin
}

/// A node binary (`retarget`, `digit_sim`, …) of the same build as this test.
pub fn node_binary(name: &str) -> PathBuf {
    let bin = wia().with_file_name(name);
    assert!(
        bin.exists(),
        "no {name} binary at {}; build the workspace (cargo build --release --workspace) first",
        bin.display()
    );
    bin
}

/// A child process whose standard output lines arrive on a channel; killed when dropped.
pub struct Process {
    pub child: Child,
    lines: Receiver<String>,
    pub seen: Vec<String>,
}

impl Process {
    /// Starts `cmd` with piped output.
    pub fn spawn(mut cmd: Command) -> Process {
        cmd.stdout(Stdio::piped()).stderr(Stdio::inherit());
        let mut child = Self::start(cmd);
        let out = child.stdout.take().expect("piped stdout");
        Self::reading(child, out)
    }

    /// Starts `cmd` and reads its standard error (a node's log) instead of its output.
    pub fn spawn_reading_stderr(mut cmd: Command) -> Process {
        cmd.stdout(Stdio::null()).stderr(Stdio::piped());
        let mut child = Self::start(cmd);
        let err = child.stderr.take().expect("piped stderr");
        Self::reading(child, err)
    }

    /// A node binary with arguments, its log read.
    pub fn node(name: &str, args: &[&str]) -> Process {
        let mut cmd = Command::new(node_binary(name));
        cmd.args(args).current_dir(repo_root());
        Self::spawn_reading_stderr(cmd)
    }

    fn start(mut cmd: Command) -> Child {
        cmd.stdin(Stdio::null());
        cmd.spawn()
            .unwrap_or_else(|e| panic!("cannot start {cmd:?}: {e}"))
    }

    fn reading(child: Child, out: impl std::io::Read + Send + 'static) -> Process {
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Process {
            child,
            lines: rx,
            seen: Vec::new(),
        }
    }

    /// A Python peer from tests/python with arguments.
    pub fn python(script: &str, args: &[&str]) -> Process {
        let mut cmd = Command::new(python());
        cmd.arg(peer_script(script))
            .args(args)
            .current_dir(repo_root().join("tests/python"));
        Process::spawn(cmd)
    }

    /// `wia` with arguments.
    pub fn wia(args: &[&str]) -> Process {
        let mut cmd = Command::new(wia());
        cmd.args(args);
        Process::spawn(cmd)
    }

    /// Waits for a line that satisfies `pred`; panics after `timeout`.
    pub fn wait_line(&mut self, timeout: Duration, pred: impl Fn(&str) -> bool) -> String {
        let end = Instant::now() + timeout;
        loop {
            let left = end.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if pred(&line) {
                        return line;
                    }
                }
                Err(_) => panic!(
                    "no matching line within {timeout:?}; output so far: {:#?}",
                    self.seen
                ),
            }
        }
    }

    /// The value of `key` in the next JSON line that has it, if one comes within `timeout`.
    pub fn poll_json(&mut self, timeout: Duration, key: &str) -> Option<serde_json::Value> {
        let end = Instant::now() + timeout;
        loop {
            let left = end.saturating_duration_since(Instant::now());
            let line = self.lines.recv_timeout(left).ok()?;
            self.seen.push(line.clone());
            if let Ok(v) = serde_json::from_str::<serde_json::Value>(&line)
                && let Some(x) = v.get(key)
            {
                return Some(x.clone());
            }
        }
    }

    /// Waits for the JSON line that has `key`, and returns its value.
    pub fn wait_json(&mut self, timeout: Duration, key: &str) -> serde_json::Value {
        let line = self.wait_line(timeout, |l| {
            serde_json::from_str::<serde_json::Value>(l).is_ok_and(|v| v.get(key).is_some())
        });
        serde_json::from_str::<serde_json::Value>(&line).expect("json")[key].clone()
    }

    /// Waits for the process to exit and returns its output lines and success.
    pub fn finish(mut self, timeout: Duration) -> (bool, Vec<String>) {
        let end = Instant::now() + timeout;
        loop {
            while let Ok(line) = self.lines.try_recv() {
                self.seen.push(line);
            }
            if let Some(status) = self.child.try_wait().expect("wait") {
                std::thread::sleep(Duration::from_millis(50));
                while let Ok(line) = self.lines.try_recv() {
                    self.seen.push(line);
                }
                return (status.success(), std::mem::take(&mut self.seen));
            }
            if Instant::now() > end {
                panic!(
                    "process did not exit within {timeout:?}; output: {:#?}",
                    self.seen
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Sends SIGINT (as Ctrl-C does).
    pub fn interrupt(&self) {
        signal(self.child.id(), "INT");
    }

    /// Sends SIGKILL.
    pub fn kill_hard(&self) {
        signal(self.child.id(), "KILL");
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn signal(pid: u32, name: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{name}"))
        .arg(pid.to_string())
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "kill -{name} {pid} failed");
}

/// Reads a bag with the Python `mcap` + `mcap-ros2-support` packages (tests/python/bag_tool.py):
/// `{"profile", "messages": [{"topic", "type", "data", …}]}`; `linear` reads without the
/// summary (as for a truncated file).
pub fn read_with_python(path: &std::path::Path, linear: bool) -> serde_json::Value {
    let t = Duration::from_secs(60);
    let mode = if linear { "read-linear" } else { "read" };
    let mut p = Process::python("bag_tool.py", &[mode, path.to_str().unwrap()]);
    let line = p.wait_line(t, |l| l.starts_with('{'));
    let (ok, _) = p.finish(t);
    assert!(ok, "the Python MCAP reader failed on {}", path.display());
    serde_json::from_str(&line).unwrap()
}

/// A Cyclone DDS publisher (tests/python/cyclone_peer.py): `count` messages of `json` (the
/// message as JSON) of type `ty` on `topic` at `rate` Hz; `extra` are further peer arguments.
pub fn cyclone_publish(
    topic: &str,
    ty: &str,
    json: &str,
    count: u32,
    rate: f64,
    extra: &[&str],
) -> Process {
    let (count, rate) = (count.to_string(), rate.to_string());
    let mut args = vec![
        "publish", "--topic", topic, "--type", ty, "--json", json, "--count", &count, "--rate",
        &rate,
    ];
    args.extend_from_slice(extra);
    Process::python("cyclone_peer.py", &args)
}

/// A Cyclone DDS subscriber (tests/python/cyclone_peer.py) printing up to `count` messages of
/// type `ty` on `topic` as JSON lines (after a `{"ready": true}` line); `extra` are further
/// peer arguments (`--best-effort`, `--timeout S`, …).
pub fn cyclone_listen(topic: &str, ty: &str, count: u32, extra: &[&str]) -> Process {
    let count = count.to_string();
    let mut args = vec!["listen", "--topic", topic, "--type", ty, "--count", &count];
    args.extend_from_slice(extra);
    Process::python("cyclone_peer.py", &args)
}
