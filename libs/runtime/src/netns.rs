//! The hermetic harness: every test (and demo) that opens a DDS participant runs inside a
//! private network namespace with only loopback, so no discovery multicast can leave the
//! machine. DDS on loopback needs three things there: `lo` up, multicast enabled on it, and
//! a route for 224.0.0.0/4 through it.
//!
//! A network namespace belongs to the thread that enters it and what that thread spawns,
//! so a multi-threaded test binary cannot switch mid-run. Instead [`run_isolated`]
//! re-executes the current test binary for just that one test inside `unshare --net`
//! (as root) or `unshare --user --map-root-user --net` (otherwise), and checks that it ran
//! and passed. Where no namespace can be made, the test fails and says why.

use std::process::Command;

/// Set inside the namespace, so the re-executed test runs its body instead of re-executing.
pub const ISOLATED_ENV: &str = "WIA_NETNS_ISOLATED";

/// Whether this process already runs in a namespace our harness made.
pub fn is_isolated() -> bool {
    std::env::var_os(ISOLATED_ENV).is_some_and(|v| v == "1")
}

/// The network interfaces of this process's network namespace (from /proc/self/net/dev,
/// which, unlike /sys/class/net, follows the namespace).
pub fn interfaces() -> Vec<String> {
    let text = std::fs::read_to_string("/proc/self/net/dev").unwrap_or_default();
    let mut names: Vec<String> = text
        .lines()
        .skip(2)
        .filter_map(|l| l.split(':').next())
        .map(|n| n.trim().to_string())
        .collect();
    names.sort();
    names
}

/// The shell snippet that prepares loopback for DDS inside a fresh namespace.
pub const SETUP_LOOPBACK: &str =
    "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo";

/// A command that runs `program args…` inside a new network namespace with loopback
/// prepared. Needs `unshare` (util-linux) and `ip` (iproute2).
pub fn isolated_command(program: &str, args: &[String]) -> Command {
    // SAFETY: geteuid has no preconditions.
    let root = unsafe { libc_geteuid() } == 0;
    let mut cmd = Command::new("unshare");
    if root {
        cmd.arg("--net");
    } else {
        cmd.args(["--user", "--map-root-user", "--net"]);
    }
    cmd.args([
        "--",
        "sh",
        "-c",
        &format!("{SETUP_LOOPBACK} && exec \"$0\" \"$@\""),
        program,
    ]);
    cmd.args(args);
    cmd.env(ISOLATED_ENV, "1");
    cmd
}

/// Re-executes the current program with its arguments inside a private network namespace
/// ([`isolated_command`]) and exits with its status — for benchmark and demo binaries whose
/// DDS part must not run on the host's network: call it when [`is_isolated`] is false.
pub fn reexec_isolated() -> ! {
    let exe = std::env::current_exe().expect("own executable path");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let status = isolated_command(&exe.to_string_lossy(), &args)
        .status()
        .expect("unshare (util-linux) runs");
    std::process::exit(status.code().unwrap_or(1));
}

unsafe extern "C" {
    #[link_name = "geteuid"]
    fn libc_geteuid() -> u32;
}

/// Runs the test `test_path` (its full name, e.g. `tests::round_trip`) isolated: called
/// outside a namespace it re-executes the test binary for that test alone inside one and
/// panics unless exactly that test ran and passed; called inside, it runs `body`.
pub fn run_isolated(test_path: &str, body: impl FnOnce()) {
    if is_isolated() {
        let visible = interfaces();
        assert!(
            visible.iter().all(|i| i == "lo"),
            "refusing to open DDS: interfaces other than loopback are visible: {visible:?}"
        );
        body();
        return;
    }
    let exe = std::env::current_exe().expect("test binary path");
    let args = vec![
        test_path.to_string(),
        "--exact".into(),
        "--nocapture".into(),
        "--test-threads=1".into(),
    ];
    let output = isolated_command(&exe.to_string_lossy(), &args).output().unwrap_or_else(|e| {
        panic!("cannot start `unshare` to make a private network namespace for DDS tests ({e}); install util-linux and iproute2")
    });
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    print!("{stdout}");
    eprint!("{stderr}");
    if stderr.contains("unshare failed")
        || stderr.contains("Operation not permitted") && !output.status.success()
    {
        panic!(
            "cannot create a private network namespace for this DDS test; run as root, or enable unprivileged \
             user namespaces (sysctl kernel.unprivileged_userns_clone=1). DDS tests never run on the host network."
        );
    }
    assert!(
        output.status.success(),
        "isolated test {test_path} failed ({})",
        output.status
    );
    assert!(
        stdout.contains("test result: ok. 1 passed"),
        "isolated run of {test_path} did not run exactly that test; is the path right?"
    );
}

/// Declares a test that opens DDS: it runs in a private network namespace.
///
/// ```ignore
/// wia_runtime::dds_test!(fn publishes_joint_states() { /* … */ });
/// ```
#[macro_export]
macro_rules! dds_test {
    ($(#[$meta:meta])* fn $name:ident() $body:block) => {
        $(#[$meta])*
        #[test]
        fn $name() {
            // The test's path inside its binary: the module path without the crate name.
            let module = module_path!();
            let path = match module.split_once("::") {
                Some((_, rest)) => format!("{rest}::{}", stringify!($name)),
                None => stringify!($name).to_string(),
            };
            $crate::netns::run_isolated(&path, || $body);
        }
    };
}
