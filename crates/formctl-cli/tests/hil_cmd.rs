//! `formctl hil`: the firmware (target/firmware/formctl-firmware.elf, from
//! scripts/build-firmware) in the loop under QEMU, one mps2-an386 per agent.
//!
//! The QEMU tests skip, saying so, when qemu-system-arm or the ELF is
//! missing; with `FORMCTL_REQUIRE_QEMU=1` (as CI sets it) they fail instead.

use crate::common::{Scratch, formctl, largest_position_difference, read_json, shipped};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// `target/firmware/NAME.elf`, as scripts/build-firmware writes it.
fn elf_named(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../target/firmware")
        .join(format!("{name}.elf"))
}

/// The ELF, or `None` (the test skips, saying why) without it or QEMU.
fn firmware_or_skip(test: &str) -> Option<PathBuf> {
    named_firmware_or_skip(test, "formctl-firmware", "scripts/build-firmware")
}

/// [`firmware_or_skip`] for the ELF `NAME` that `build` writes.
fn named_firmware_or_skip(test: &str, name: &str, build: &str) -> Option<PathBuf> {
    let qemu = Command::new("qemu-system-arm")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    let elf = elf_named(name);
    let missing = match (qemu, elf.is_file()) {
        (false, _) => "qemu-system-arm is not installed (apt-get install qemu-system-arm)".into(),
        (true, false) => format!("no target/firmware/{name}.elf (run {build})"),
        (true, true) => return Some(elf),
    };
    if std::env::var("FORMCTL_REQUIRE_QEMU").is_ok_and(|v| v == "1") {
        panic!("FORMCTL_REQUIRE_QEMU=1 but {missing}");
    }
    eprintln!("SKIPPED {test}: {missing}");
    None
}

fn read(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{}/{file}: {e}", dir.display()))
}

/// `formctl run` and `formctl hil` of one scenario with `sets`, into
/// `run/` and `hil/`; `extra` goes to hil only.
fn run_and_hil(
    s: &Scratch,
    stem: &str,
    sets: &[&str],
    elf: &Path,
    extra: &[&str],
) -> (PathBuf, PathBuf) {
    let (run, hil) = (s.path("run"), s.path("hil"));
    let file = shipped(stem);
    let mut args: Vec<String> = vec![file.display().to_string()];
    for k in sets {
        args.extend(["--set".into(), k.to_string()]);
    }
    let common = ["--no-plots", "--quiet", "--out"];
    let mut r: Vec<String> = vec!["run".into()];
    r.extend(args.iter().cloned());
    r.extend(common.iter().map(|x| x.to_string()));
    r.push(run.display().to_string());
    formctl(&r).expect_code(0);
    let mut h: Vec<String> = vec!["hil".into()];
    h.extend(args);
    h.extend(["--qemu".into(), elf.display().to_string()]);
    h.extend(common.iter().map(|x| x.to_string()));
    h.push(hil.display().to_string());
    h.extend(extra.iter().map(|x| x.to_string()));
    formctl(&h).expect_code(0);
    (run, hil)
}

fn agents(hil: &Path) -> Vec<serde_json::Value> {
    read_json(&hil.join("hil.json"))["agents"]
        .as_array()
        .expect("agents")
        .clone()
}

#[test]
fn paper_sampled_on_seven_firmwares_is_the_reference_run_byte_for_byte() {
    let Some(elf) = firmware_or_skip("paper_sampled_on_seven_firmwares") else {
        return;
    };
    let s = Scratch::new("hil-paper-sampled");
    // formctl run picks the fast engine here; the firmware computes what
    // the reference engine computes (its local frames), hil's engine.
    let (run, hil) = run_and_hil(
        &s,
        "paper-sampled",
        &["simulation.engine=reference"],
        &elf,
        &[],
    );
    assert!(
        read(&run, "trajectory.csv") == read(&hil, "trajectory.csv"),
        "trajectory.csv differs"
    );
    assert!(
        read(&run, "errors.csv") == read(&hil, "errors.csv"),
        "errors.csv differs"
    );
    let a = agents(&hil);
    assert_eq!(a.len(), 7);
    for (i, x) in a.iter().enumerate() {
        assert_eq!(x["agent"], i + 1);
        assert_eq!(x["float_bits"], 64, "{x}");
        // 601 samples, the configuration and the closing Stats.
        assert_eq!(x["frames_sent"], 603, "{x}");
        assert_eq!(x["frames_received"], 603, "{x}");
        assert_eq!(
            (x["frames_bad"].as_u64(), x["error_frames"].as_u64()),
            (Some(0), Some(0))
        );
        let ins = &x["instructions_per_step"];
        assert_eq!(ins["count"], 601, "{x}");
        let (min, max) = (ins["min"].as_f64().unwrap(), ins["max"].as_f64().unwrap());
        assert!(1000.0 < min && min <= max && max < 1e6, "{x}");
        let fw = &x["firmware"];
        let (peak, size) = (
            fw["stack_peak_bytes"].as_u64().unwrap(),
            fw["stack_size_bytes"].as_u64().unwrap(),
        );
        assert!(256 < peak && peak < size, "{x}");
        assert_eq!(fw["frames_bad"], 0);
    }
}

/// `formctl ARGS... FILE --set simulation.duration=10 --no-plots --out DIR`
/// (not quiet, so warnings show), expected to exit 0; its stderr.
fn ten_seconds(args: &[&str], file: &str, dir: &Path) -> String {
    let dir = dir.display().to_string();
    let mut a = vec![args[0], file];
    a.extend(&args[1..]);
    a.extend([
        "--set",
        "simulation.duration=10",
        "--no-plots",
        "--out",
        &dir,
    ]);
    let out = formctl(&a);
    out.expect_code(0);
    out.stderr.clone()
}

#[test]
fn an_f32_firmware_says_so_and_computes_the_same_law_in_single_precision() {
    let Some(elf32) = named_firmware_or_skip(
        "an_f32_firmware_says_so",
        "formctl-firmware-f32",
        "scripts/build-firmware --f32",
    ) else {
        return;
    };
    let Some(elf64) = firmware_or_skip("an_f32_firmware_says_so") else {
        return;
    };
    let s = Scratch::new("hil-f32");
    let (run, hil, hil64) = (s.path("run"), s.path("hil"), s.path("hil64"));
    let file = shipped("paper-sampled").display().to_string();
    let (elf32, elf64) = (elf32.display().to_string(), elf64.display().to_string());
    ten_seconds(
        &["run", "--set", "simulation.engine=reference"],
        &file,
        &run,
    );
    let warned = ten_seconds(&["hil", "--qemu", &elf32], &file, &hil);
    assert!(
        warned.contains("agent(s) 1, 2, 3, 4, 5, 6, 7 computes in f32"),
        "{warned}"
    );
    for a in agents(&hil) {
        assert_eq!(a["float_bits"], 32, "{a}");
    }
    // The f64 firmware is not warned about, and gives the reference's bits.
    let quiet = ten_seconds(&["hil", "--qemu", &elf64], &file, &hil64);
    assert!(!quiet.contains("computes in f32"), "{quiet}");
    assert!(read(&run, "trajectory.csv") == read(&hil64, "trajectory.csv"));
    // The reference engine computes in f64: the f32 law is the same law
    // (a position within 1e-4 over 101 steps; 1e-5 measured over 601) but
    // not the same bits.
    let d = largest_position_difference(&run.join("trajectory.csv"), &hil.join("trajectory.csv"));
    assert!(0.0 < d && d < 1e-4, "f32 against f64: {d}");
}

#[test]
fn robotarium_unicycles_on_firmware_are_formctl_run_byte_for_byte() {
    let Some(elf) = firmware_or_skip("robotarium_unicycles_on_firmware") else {
        return;
    };
    let s = Scratch::new("hil-robotarium");
    // Unicycles run on the reference engine: plain `formctl run`.
    let sets = ["safety.barrier=none", "simulation.duration=8"];
    let (run, hil) = run_and_hil(&s, "robotarium", &sets, &elf, &[]);
    for f in ["trajectory.csv", "robot.csv", "errors.csv"] {
        assert!(read(&run, f) == read(&hil, f), "{f} differs");
    }
}

#[test]
fn a_corrupted_frame_gets_an_error_frame_and_the_run_goes_on() {
    let Some(elf) = firmware_or_skip("a_corrupted_frame_gets_an_error_frame") else {
        return;
    };
    let s = Scratch::new("hil-corrupt");
    let sets = ["simulation.engine=reference", "simulation.duration=2"];
    let (run, hil) = run_and_hil(
        &s,
        "paper-sampled",
        &sets,
        &elf,
        &["--inject-corruption", "2:5"],
    );
    assert!(read(&run, "trajectory.csv") == read(&hil, "trajectory.csv"));
    for x in agents(&hil) {
        let hit = x["agent"] == 2;
        // The corrupted copy is one more frame each way; the firmware
        // answered it with an error frame and counted it.
        assert_eq!(x["error_frames"], u64::from(hit), "{x}");
        assert_eq!(x["firmware"]["frames_bad"], u64::from(hit), "{x}");
        assert_eq!(x["frames_sent"], 23 + u64::from(hit), "{x}");
    }
}

/// Processes whose command line has `needle`.
fn processes_with(needle: &str) -> Vec<u32> {
    let mut found = Vec::new();
    for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let cmd = std::fs::read(e.path().join("cmdline")).unwrap_or_default();
        if String::from_utf8_lossy(&cmd).contains(needle) {
            found.push(pid);
        }
    }
    found
}

#[test]
fn a_killed_firmware_stops_hil_naming_the_agent_and_leaves_no_qemu() {
    let Some(elf) = firmware_or_skip("a_killed_firmware_stops_hil") else {
        return;
    };
    let s = Scratch::new("hil-kill");
    let child = Command::new(crate::common::bin())
        .args([
            "hil",
            &shipped("paper-sampled").display().to_string(),
            "--qemu",
        ])
        .arg(&elf)
        .args(["--no-plots", "--quiet", "--out"])
        .arg(s.path("hil"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("formctl starts");
    let needle = format!("formctl-hil-{}-", child.id());
    let started = Instant::now();
    // Agent 3's QEMU, once the loop is under way.
    let victim = loop {
        let third = processes_with(&format!("{needle}0/agent3.sock"));
        if !third.is_empty() && started.elapsed() > Duration::from_secs(3) {
            break third[0];
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "QEMU did not start"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(processes_with(&needle).len(), 7, "seven QEMU instances");
    Command::new("kill")
        .args(["-9", &victim.to_string()])
        .status()
        .expect("kill runs");
    let out = child.wait_with_output().expect("formctl ends");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{stderr}");
    assert!(
        stderr.contains("agent 3 at step ") && stderr.contains("(t = "),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(processes_with(&needle).is_empty(), "QEMU left behind");
    // What was recorded before the failure is written, and hil.json says why.
    let doc = read_json(&s.path("hil").join("hil.json"));
    assert_eq!(doc["failure"]["agent"], 3, "{doc}");
}

#[test]
fn what_the_firmware_does_not_carry_is_refused_by_name() {
    // Refused before any QEMU starts (the ELF is not even looked at).
    let cases: [(&str, &[&str], &str); 5] = [
        ("paper-continuous", &[], "continuous"),
        ("noisy-sensors", &[], "[noise]"),
        ("delayed-sampling", &[], "synchronous"),
        ("agent-failures", &["simulation.mode=sampled"], "[[events]]"),
        ("robotarium", &[], "[safety] barrier"),
    ];
    for (stem, sets, says) in cases {
        let mut args = vec!["hil".to_string(), shipped(stem).display().to_string()];
        for k in sets {
            args.extend(["--set".to_string(), k.to_string()]);
        }
        args.extend(["--qemu", "/nonexistent.elf", "--quiet"].map(String::from));
        formctl(&args)
            .expect_code(1)
            .stderr_has(&["does not carry", says]);
    }
}

#[test]
fn a_file_that_is_not_an_arm_firmware_is_refused_before_qemu_starts() {
    let Some(_) = firmware_or_skip("a_file_that_is_not_an_arm_firmware") else {
        return;
    };
    let s = Scratch::new("hil-not-elf");
    let text = s.write("notes.txt", "not an elf, and longer than an ELF header");
    // An ELF's magic, cut short of a header.
    let cut = s.path("cut.elf");
    std::fs::write(&cut, b"\x7fELF\x01\x01").unwrap();
    // The formctl binary: an ELF, but 64-bit and for the host.
    let host = crate::common::bin().to_string();
    let file = shipped("paper-sampled").display().to_string();
    for (elf, says) in [
        (text.display().to_string(), "is not an ELF file"),
        (cut.display().to_string(), "is not an ELF file"),
        (host, "is not a 32-bit little-endian ELF"),
    ] {
        let out = formctl(&["hil", &file, "--qemu", &elf, "--quiet"]);
        out.expect_code(1);
        assert!(out.stderr.contains(says), "{}", out.stderr);
        assert!(
            out.stderr.contains("scripts/build-firmware"),
            "{}",
            out.stderr
        );
    }
    let out = formctl(&["hil", &file, "--qemu", "--timeout-ms", "0"]);
    out.expect_code(2);
    assert!(out.stderr.contains("--timeout-ms"), "{}", out.stderr);
}

#[test]
fn a_missing_qemu_names_the_debian_package() {
    let s = Scratch::new("hil-no-qemu");
    let fake = s.write("fake.elf", "not an elf");
    let out = Command::new(crate::common::bin())
        .args([
            "hil",
            &shipped("paper-sampled").display().to_string(),
            "--qemu",
        ])
        .arg(&fake)
        .arg("--quiet")
        .env("PATH", s.path("empty"))
        .output()
        .expect("formctl runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("install the Debian package qemu-system-arm"),
        "{stderr}"
    );
}

/// QEMU instances with their UART on a pseudo-terminal (`-serial pty`):
/// real serial devices for `--serial`. Killed when dropped.
/// (QEMU prints its pty on stdout, kept open while it runs.)
struct PtyFirmwares(
    Vec<std::process::Child>,
    Vec<std::io::BufReader<std::process::ChildStdout>>,
);

impl Drop for PtyFirmwares {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Starts `n` firmwares on ptys; returns them and the pty paths.
fn pty_firmwares(elf: &Path, n: usize) -> (PtyFirmwares, Vec<String>) {
    use std::io::{BufRead, BufReader};
    let mut qemus = PtyFirmwares(Vec::new(), Vec::new());
    let mut ptys = Vec::new();
    for _ in 0..n {
        let mut c = Command::new("qemu-system-arm")
            .args(["-M", "mps2-an386", "-display", "none", "-monitor", "none"])
            .args(["-icount", "shift=0", "-serial", "pty", "-kernel"])
            .arg(elf)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("qemu starts");
        let mut stdout = BufReader::new(c.stdout.take().expect("piped"));
        qemus.0.push(c);
        // "char device redirected to /dev/pts/N (label serial0)"
        let mut line = String::new();
        while !line.contains("/dev/pts/") {
            line.clear();
            assert!(
                stdout.read_line(&mut line).expect("QEMU's stdout") > 0,
                "QEMU names no pty"
            );
        }
        qemus.1.push(stdout);
        let start = line.find("/dev/pts/").unwrap();
        let path: String = line[start..]
            .chars()
            .take_while(|c| !c.is_whitespace())
            .collect();
        ptys.push(path);
    }
    (qemus, ptys)
}

#[test]
fn serial_ports_carry_the_same_loop_byte_for_byte() {
    let Some(elf) = firmware_or_skip("serial_ports_carry_the_same_loop") else {
        return;
    };
    let s = Scratch::new("hil-serial");
    let sets = ["simulation.engine=reference", "simulation.duration=2"];
    let (_qemus, ptys) = pty_firmwares(&elf, 7);
    let (run, hil) = (s.path("run"), s.path("hil"));
    let file = shipped("paper-sampled").display().to_string();
    let mut r = vec!["run".to_string(), file.clone()];
    let mut h = vec!["hil".to_string(), file, "--serial".to_string()];
    h.extend(ptys);
    for k in sets {
        for v in [&mut r, &mut h] {
            v.extend(["--set".to_string(), k.to_string()]);
        }
    }
    for (v, out) in [(&mut r, &run), (&mut h, &hil)] {
        v.extend(["--no-plots", "--quiet", "--out"].map(String::from));
        v.push(out.display().to_string());
    }
    formctl(&r).expect_code(0);
    formctl(&h).expect_code(0);
    assert!(read(&run, "trajectory.csv") == read(&hil, "trajectory.csv"));
    let doc = read_json(&hil.join("hil.json"));
    assert_eq!(doc["transport"]["kind"], "serial", "{doc}");
    assert_eq!(doc["transport"]["ports"].as_array().map(Vec::len), Some(7));
}
