//! One `qemu-system-arm -M mps2-an386` per agent, its UART on a Unix
//! socket, every one stopped however formctl ends.
//!
//! * Dropping [`Qemu`] kills and reaps every instance (normal ends, errors,
//!   panics) and removes the sockets' directory.
//! * Each instance is started with `PR_SET_PDEATHSIG = SIGKILL`: the kernel
//!   kills it when formctl dies, whatever kills formctl (Ctrl-C, `kill`,
//!   a crash), so none outlives it.
//! * `-icount shift=0`: one guest instruction is 1 ns of virtual time, so
//!   the 25 MHz SysTick ticks once per 40 instructions
//!   ([`INSTRUCTIONS_PER_TICK`]), deterministically.

use crate::link::{self, Link};
use std::io;
use std::os::unix::net::UnixStream;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The emulator.
pub const QEMU: &str = "qemu-system-arm";
/// The Debian package that has it.
pub const QEMU_PACKAGE: &str = "qemu-system-arm";
/// The machine: Arm's MPS2 with the AN386 image (a Cortex-M4F).
pub const MACHINE: &str = "mps2-an386";
/// `-icount shift=N`: each instruction is `2^N` ns of virtual time.
pub const ICOUNT_SHIFT: u32 = 0;
/// The machine's system clock, which SysTick counts on (Hz).
pub const CLOCK_HZ: f64 = 25e6;
/// Instructions per SysTick tick under `-icount shift=0`: 40 ns a tick,
/// 1 ns an instruction.
pub const INSTRUCTIONS_PER_TICK: f64 = 1e9 / CLOCK_HZ / (1u64 << ICOUNT_SHIFT) as f64;

/// How long an instance may take to open its socket.
const START_TIMEOUT: Duration = Duration::from_secs(20);

/// The running instances.
pub struct Qemu {
    children: Vec<Child>,
    dir: PathBuf,
}

static RUNS: AtomicUsize = AtomicUsize::new(0);

/// Refuses a file that is not a 32-bit little-endian ARM ELF (QEMU would
/// start it and reset the link, which says nothing of why).
fn check_elf(elf: &Path) -> Result<(), String> {
    let mut head = [0u8; 20];
    let read = std::fs::File::open(elf).and_then(|mut f| {
        use std::io::Read;
        f.read(&mut head)
    });
    let n = read.map_err(|e| format!("cannot read the firmware `{}`: {e}", elf.display()))?;
    let what = if n < head.len() || head[..4] != *b"\x7fELF" {
        "is not an ELF file"
    } else if head[4] != 1 || head[5] != 1 {
        "is not a 32-bit little-endian ELF"
    } else if u16::from_le_bytes([head[18], head[19]]) != 40 {
        "is an ELF for another machine, not ARM"
    } else {
        return Ok(());
    };
    Err(format!(
        "the firmware `{}` {what}: give the ELF scripts/build-firmware writes (target/firmware/formctl-firmware.elf)",
        elf.display()
    ))
}

impl Qemu {
    /// Starts `agents` instances of `elf`; returns them and one link per
    /// agent. Errors say what is missing (QEMU and its Debian package, the
    /// ELF) or which instance did not start.
    pub fn start(elf: &Path, agents: usize) -> Result<(Qemu, Vec<Box<dyn Link>>), String> {
        if !elf.is_file() {
            return Err(format!(
                "no firmware at `{}`: run scripts/build-firmware (it writes target/firmware/formctl-firmware.elf) or give --qemu ELF",
                elf.display()
            ));
        }
        match Command::new(QEMU).arg("--version").output() {
            Ok(o) if o.status.success() => {}
            Ok(_) | Err(_) => {
                return Err(format!(
                    "`{QEMU}` is not installed or does not run: install the Debian package {QEMU_PACKAGE} (apt-get install -y {QEMU_PACKAGE})"
                ));
            }
        }
        check_elf(elf)?;
        let n = RUNS.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("formctl-hil-{}-{n}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|e| format!("`{}`: {e}", dir.display()))?;
        let mut qemu = Qemu {
            children: Vec::new(),
            dir,
        };
        for i in 0..agents {
            let child = qemu
                .spawn(elf, i)
                .map_err(|e| format!("agent {}: cannot start {QEMU}: {e}", i + 1))?;
            qemu.children.push(child);
        }
        let mut links: Vec<Box<dyn Link>> = Vec::new();
        for i in 0..agents {
            links.push(Box::new(link::unix(qemu.connect(i)?)));
        }
        Ok((qemu, links))
    }

    fn socket(&self, i: usize) -> PathBuf {
        self.dir.join(format!("agent{}.sock", i + 1))
    }

    fn spawn(&self, elf: &Path, i: usize) -> io::Result<Child> {
        let log = std::fs::File::create(self.dir.join(format!("agent{}.log", i + 1)))?;
        let mut cmd = Command::new(QEMU);
        cmd.args(["-M", MACHINE, "-display", "none", "-monitor", "none"])
            .args(["-icount", &format!("shift={ICOUNT_SHIFT}")])
            .arg("-kernel")
            .arg(elf)
            .arg("-chardev")
            .arg(format!(
                "socket,id=uart,path={},server=on,wait=on",
                self.socket(i).display()
            ))
            .args(["-serial", "chardev:uart"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log);
        // SAFETY: prctl is async-signal-safe; it only asks the kernel to
        // kill the child when this process dies.
        unsafe {
            cmd.pre_exec(|| {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                    return Err(io::Error::last_os_error());
                }
                Ok(())
            });
        }
        cmd.spawn()
    }

    /// Connects to instance i's UART once its socket is there.
    fn connect(&mut self, i: usize) -> Result<UnixStream, String> {
        let path = self.socket(i);
        let started = Instant::now();
        loop {
            if let Ok(s) = UnixStream::connect(&path) {
                return Ok(s);
            }
            if let Ok(Some(status)) = self.children[i].try_wait() {
                let log = std::fs::read_to_string(self.dir.join(format!("agent{}.log", i + 1)))
                    .unwrap_or_default();
                return Err(format!(
                    "agent {}: {QEMU} exited ({status}) before its UART opened: {}",
                    i + 1,
                    log.trim()
                ));
            }
            if started.elapsed() > START_TIMEOUT {
                return Err(format!(
                    "agent {}: {QEMU} did not open its UART socket within {} s",
                    i + 1,
                    START_TIMEOUT.as_secs()
                ));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// The instances' process ids, agent order.
    pub fn pids(&self) -> Vec<u32> {
        self.children.iter().map(Child::id).collect()
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        for c in &mut self.children {
            let _ = c.kill();
        }
        for c in &mut self.children {
            let _ = c.wait();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
