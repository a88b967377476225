//! The loop with the firmware's code in this process (no emulator): the
//! engine's own trajectory to the bit, the failures named.

use formctl_hil::link::InProcess;
use formctl_hil::{Hil, Link};
use formctl_sim::{Recording, Simulation};
use std::io;
use std::time::{Duration, Instant};

fn simulation(stem: &str, sets: &[&str]) -> Simulation {
    let path = format!("{}/../../scenarios/{stem}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).expect("shipped scenario");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let s = formctl_io::scenario::parse_scenario_with_overrides(&text, &sets).expect("valid");
    formctl_io::runner::simulation(&s).expect("a simulation")
}

fn in_process(n: usize) -> Hil {
    let links: Vec<Box<dyn Link>> = (0..n)
        .map(|_| Box::new(InProcess::new()) as Box<dyn Link>)
        .collect();
    Hil::new(links, Duration::from_millis(500))
}

/// Every recorded number, as bits (so -0.0 and 0.0 differ, as in a CSV).
fn bits(r: &Recording) -> Vec<u64> {
    let mut v: Vec<u64> = r.t.iter().map(|t| t.to_bits()).collect();
    v.extend(
        r.positions
            .iter()
            .flat_map(|p| [p.x.to_bits(), p.y.to_bits()]),
    );
    v.extend(r.alphahat.iter().map(|a| a.to_bits()));
    if let Some(rb) = &r.robot {
        v.extend(
            rb.theta
                .iter()
                .chain(&rb.v)
                .chain(&rb.omega)
                .map(|x| x.to_bits()),
        );
        v.extend(rb.axle.iter().flat_map(|p| [p.x.to_bits(), p.y.to_bits()]));
    }
    v
}

fn same_as_the_engine(stem: &str, sets: &[&str]) {
    let sim = simulation(stem, sets);
    let mut own = Recording::default();
    let own_report = sim.run(&mut own).expect("runs");
    let mut hil = in_process(sim.problem().agents());
    hil.configure(&sim).expect("configured");
    let mut sourced = Recording::default();
    let report = sim.run_with_source(&mut hil, &mut sourced).expect("runs");
    assert!(hil.failure().is_none(), "{:?}", hil.failure());
    assert_eq!(own.len(), sourced.len());
    assert!(
        bits(&own) == bits(&sourced),
        "{stem} {sets:?}: the sourced run differs"
    );
    assert_eq!(own_report.metrics, report.metrics);
    assert_eq!(own_report.robot, report.robot);
}

#[test]
fn the_firmware_code_gives_the_engines_trajectory_to_the_bit() {
    same_as_the_engine(
        "paper-sampled",
        &["simulation.engine=reference", "simulation.duration=20"],
    );
    // The variants the firmware runs: the compensated hold, saturation and
    // the angle-error modes.
    same_as_the_engine("compensated-hold", &["simulation.engine=reference"]);
    same_as_the_engine(
        "saturated",
        &["simulation.engine=reference", "simulation.mode=sampled"],
    );
    same_as_the_engine(
        "shortest-twisted",
        &[
            "simulation.engine=reference",
            "simulation.mode=sampled",
            "simulation.duration=20",
        ],
    );
    // Unicycles with a testbed's profile (Euler steps, its clipping).
    same_as_the_engine(
        "robotarium",
        &["safety.barrier=none", "simulation.duration=20"],
    );
}

/// A link whose firmware never answers.
struct Silent;

impl Link for Silent {
    fn send(&mut self, _: &[u8]) -> io::Result<()> {
        Ok(())
    }
    fn recv(&mut self, deadline: Instant) -> io::Result<Option<Vec<u8>>> {
        std::thread::sleep(deadline.saturating_duration_since(Instant::now()));
        Ok(None)
    }
}

/// A firmware of the next protocol version: every answer is a valid frame
/// of it.
struct NextVersion;

impl Link for NextVersion {
    fn send(&mut self, _: &[u8]) -> io::Result<()> {
        Ok(())
    }
    fn recv(&mut self, _: Instant) -> io::Result<Option<Vec<u8>>> {
        let mut payload = vec![formctl_wire::VERSION + 1, 3, 0, 0, 0, 0, 0];
        let crc = formctl_wire::frame::CRC16.checksum(&payload);
        payload.extend(crc.to_le_bytes());
        let mut out = vec![0u8; 64];
        let n = cobs_encode(&payload, &mut out);
        out.truncate(n);
        Ok(Some(out))
    }
}

/// COBS, written out (the test does not trust the crate it checks).
fn cobs_encode(data: &[u8], out: &mut [u8]) -> usize {
    let (mut code_at, mut n, mut code) = (0, 1, 1u8);
    for &b in data {
        if b == 0 {
            out[code_at] = code;
            (code_at, code) = (n, 1);
            n += 1;
        } else {
            out[n] = b;
            n += 1;
            code += 1;
        }
    }
    out[code_at] = code;
    n
}

#[test]
fn silence_and_another_version_are_named_with_the_agent() {
    let sim = simulation(
        "paper-sampled",
        &["simulation.engine=reference", "simulation.duration=1"],
    );
    let n = sim.problem().agents();
    let v = formctl_wire::VERSION;
    for (bad, says) in [
        (
            Box::new(Silent) as Box<dyn Link>,
            "did not answer within 100 ms".to_string(),
        ),
        (
            Box::new(NextVersion),
            format!("speaks protocol version {}, this formctl speaks {v}", v + 1),
        ),
    ] {
        let mut links: Vec<Box<dyn Link>> = (0..n)
            .map(|_| Box::new(InProcess::new()) as Box<dyn Link>)
            .collect();
        links[4] = bad;
        let mut hil = Hil::new(links, Duration::from_millis(100));
        let f = hil.configure(&sim).expect_err("agent 5 fails");
        assert_eq!((f.agent, f.step), (5, None));
        assert!(f.reason.contains(&says), "{f}");
    }
}

#[test]
fn a_firmware_that_stops_mid_run_ends_the_run_at_that_agent_and_time() {
    /// The firmware's code, silent from its 8th frame on.
    struct Dies(InProcess, usize);
    impl Link for Dies {
        fn send(&mut self, b: &[u8]) -> io::Result<()> {
            self.1 += 1;
            if self.1 < 8 { self.0.send(b) } else { Ok(()) }
        }
        fn recv(&mut self, d: Instant) -> io::Result<Option<Vec<u8>>> {
            self.0.recv(d)
        }
    }
    let sim = simulation(
        "paper-sampled",
        &["simulation.engine=reference", "simulation.duration=5"],
    );
    let n = sim.problem().agents();
    let mut links: Vec<Box<dyn Link>> = (0..n)
        .map(|_| Box::new(InProcess::new()) as Box<dyn Link>)
        .collect();
    links[2] = Box::new(Dies(InProcess::new(), 0));
    let mut hil = Hil::new(links, Duration::from_millis(100));
    hil.configure(&sim).expect("configured");
    let mut rec = Recording::default();
    let report = sim.run_with_source(&mut hil, &mut rec).expect("runs");
    // Frame 1 configured it, frames 2..7 were steps 0..5: step 6 (t = 0.6)
    // is the first without an answer.
    let f = hil.failure().expect("a failure").clone();
    assert_eq!((f.agent, f.step), (3, Some(6)), "{f}");
    assert!((f.t - 0.6).abs() < 1e-12);
    let d = report.divergence.expect("the run stopped");
    assert_eq!((d.agent, d.t), (Some(3), f.t));
    assert!(d.reason.contains("did not answer"), "{}", d.reason);
}
