//! The wire protocol: round trips, every corruption class detected, and
//! the server's answers (command in closed form, every refusal counted).

use formctl_wire::frame::{CRC16, Fed, FrameReader};
use formctl_wire::message::{Edge, Pair};
use formctl_wire::server::NoTimer;
use formctl_wire::*;
use proptest::prelude::*;

fn encode_vec<T: serde::Serialize>(m: &T) -> Vec<u8> {
    let mut out = [0u8; MAX_FRAME];
    let n = encode(m, &mut out).expect("fits");
    out[..n].to_vec()
}

/// The frame's bytes before its 0x00, decoded.
fn decode_frame(frame: &[u8]) -> Result<HostMessage, WireError> {
    assert_eq!(frame.last(), Some(&0), "a frame ends with 0x00");
    let mut body = frame[..frame.len() - 1].to_vec();
    decode::<HostMessage>(&mut body)
}

fn config(n: usize) -> Config {
    let edges: Vec<Edge> = (0..n)
        .map(|k| Edge {
            weight: 1.0 + k as f64,
            spacing: 0.3 * k as f64,
        })
        .collect();
    Config {
        agent: 3,
        gains: [0.5, 1.0, -1.0, 1.1],
        radius: 2.0,
        edges: Bounded::from_slice(&edges).expect("within capacity"),
        angle_error: AngleErrorMode::Continuous,
        compensate_hold: None,
        max_speed: None,
        robot: None,
    }
}

fn measurement(step: u32, neighbours: &[Pair]) -> Measurement {
    Measurement {
        step,
        t: 0.1 * f64::from(step),
        target: [-1.5, 0.0],
        target_velocity: [0.2, -0.1],
        neighbours: Bounded::from_slice(neighbours).expect("within capacity"),
        heading: None,
    }
}

#[test]
fn crc_is_crc16_ibm_3740() {
    assert_eq!(CRC16.checksum(b"123456789"), 0x29B1);
}

#[test]
fn the_largest_messages_fit_in_a_frame() {
    let full: Vec<Pair> = (0..MAX_NEIGHBOURS).map(|k| [k as f64, -1.0]).collect();
    let mut m = measurement(u32::MAX, &full);
    m.heading = Some(Heading {
        theta: 1.0,
        frame: [0.6, 0.8],
    });
    let mut c = config(MAX_NEIGHBOURS);
    c.compensate_hold = Some(0.1);
    c.max_speed = Some(1.0);
    c.robot = Some(RobotConfig {
        projection: 0.05,
        max_linear: 0.2,
        max_angular: 3.6,
        wheels: Some(WheelsConfig {
            wheel_radius: 0.016,
            axle_length: 0.105,
            max_wheel_speed: Some(12.5),
        }),
    });
    for msg in [HostMessage::Measure(m), HostMessage::Configure(c)] {
        let f = encode_vec(&msg);
        assert!(f.len() <= MAX_FRAME);
        assert_eq!(decode_frame(&f), Ok(msg));
    }
}

#[test]
fn a_frame_has_no_zero_inside_and_ends_with_one() {
    let f = encode_vec(&HostMessage::Measure(measurement(7, &[[0.0, 0.0]])));
    assert!(f[..f.len() - 1].iter().all(|&b| b != 0));
    assert_eq!(*f.last().unwrap(), 0);
}

#[test]
fn another_version_is_refused_with_its_number() {
    // Frames as the previous version's sender and the next one's would
    // write them: valid CRC, their own version byte.
    for other in [VERSION - 1, VERSION + 1] {
        let mut payload = vec![other];
        payload.extend(postcard::to_allocvec(&HostMessage::Stats).unwrap());
        let crc = CRC16.checksum(&payload);
        payload.extend(crc.to_le_bytes());
        let mut frame = cobs::encode_vec(&payload);
        assert_eq!(
            decode::<HostMessage>(&mut frame),
            Err(WireError::Version { found: other })
        );
    }
}

#[test]
fn a_good_crc_over_a_bad_body_is_a_body_error() {
    let mut payload = vec![VERSION, 0xEE, 0x01];
    let crc = CRC16.checksum(&payload);
    payload.extend(crc.to_le_bytes());
    let mut frame = cobs::encode_vec(&payload);
    assert_eq!(decode::<HostMessage>(&mut frame), Err(WireError::Body));
}

#[test]
fn lengths_out_of_range_are_refused() {
    for n in [0usize, 1, 2] {
        let mut f = vec![1u8; n];
        assert_eq!(
            decode::<HostMessage>(&mut f),
            Err(WireError::Length { found: n })
        );
    }
    let mut long = vec![1u8; MAX_FRAME + 1];
    assert_eq!(
        decode::<HostMessage>(&mut long),
        Err(WireError::Length {
            found: MAX_FRAME + 1
        })
    );
}

#[test]
fn broken_stuffing_is_a_cobs_error() {
    // A code byte that points past the end of the frame.
    let mut f = vec![0x09u8, 1, 2, 3];
    assert_eq!(decode::<HostMessage>(&mut f), Err(WireError::Cobs));
}

#[test]
fn every_single_bit_flip_and_every_truncation_is_detected() {
    let msgs = [
        HostMessage::Measure(measurement(41, &[[1.0, 2.0], [-0.5, 0.25]])),
        HostMessage::Configure(config(3)),
        HostMessage::Stats,
    ];
    for msg in msgs {
        let f = encode_vec(&msg);
        let body = &f[..f.len() - 1];
        for pos in 0..body.len() {
            for bit in 0..8 {
                let mut bad = body.to_vec();
                bad[pos] ^= 1 << bit;
                // A flip to 0x00 splits the frame: each part must fail.
                for part in bad.split(|&b| b == 0) {
                    let mut p = part.to_vec();
                    assert!(
                        decode::<HostMessage>(&mut p).is_err(),
                        "flip of bit {bit} of byte {pos} of {msg:?} went undetected"
                    );
                }
            }
        }
        for cut in 0..body.len() {
            let mut p = body[..cut].to_vec();
            assert!(decode::<HostMessage>(&mut p).is_err(), "prefix {cut}");
        }
    }
}

#[test]
fn the_reader_splits_frames_and_drops_an_overlong_one() {
    let a = encode_vec(&HostMessage::Stats);
    let mut stream = vec![0xAAu8; 40]; // junk longer than the buffer
    stream.push(0);
    stream.extend(&a);
    let mut reader = FrameReader::<16>::new();
    let mut seen = Vec::new();
    for &b in &stream {
        match reader.feed(b) {
            Fed::Pending => {}
            Fed::Overflow(n) => seen.push(Err(n)),
            Fed::Frame(f) => seen.push(Ok(decode::<HostMessage>(f))),
        }
    }
    assert_eq!(seen, vec![Err(40), Ok(Ok(HostMessage::Stats))]);
}

fn answer(server: &mut Server, msg: &HostMessage) -> FirmwareMessage {
    let mut f = encode_vec(msg);
    f.pop();
    answer_raw(server, &mut f)
}

fn answer_raw(server: &mut Server, frame: &mut [u8]) -> FirmwareMessage {
    let mut out = [0u8; MAX_FRAME];
    let n = server.handle(frame, &mut out, &mut NoTimer);
    assert!(n > 0, "every non-empty frame gets an answer");
    decode::<FirmwareMessage>(&mut out[..n - 1]).expect("the answer decodes")
}

#[test]
fn the_command_is_the_papers_law_in_closed_form() {
    let mut s = Server::new();
    let c = config(2);
    assert!(matches!(
        answer(&mut s, &HostMessage::Configure(c)),
        FirmwareMessage::Configured {
            agent: 3,
            neighbours: 2,
            capacity: 16,
            float_bits: 64,
        }
    ));
    let nb = [[-1.5, 1.0], [-3.0, 0.5]];
    let FirmwareMessage::Command(cmd) = answer(&mut s, &HostMessage::Measure(measurement(0, &nb)))
    else {
        panic!("a command")
    };
    // u = lambda rho f [gamma (R^2 - rho^2); mu] + v0, with
    // f = c + mu sum_j a_j tanh(alphahat_j - d_j), alphahat from atan2.
    let [lambda, gamma, mu, cc] = c.gains;
    let rho = 1.5f64;
    let mut f = cc;
    for (k, p) in nb.iter().enumerate() {
        let (ux, uy) = (rho, 0.0); // -p_0
        let (wx, wy) = (p[0] + rho, p[1]);
        let a = (ux * wy - uy * wx)
            .atan2(ux * wx + uy * wy)
            .rem_euclid(std::f64::consts::TAU);
        let e = c.edges.as_slice()[k];
        f += mu * e.weight * (a - e.spacing).tanh();
    }
    let want = [
        lambda * rho * f * gamma * (4.0 - rho * rho) + 0.2,
        lambda * rho * f * mu - 0.1,
    ];
    assert!(
        (cmd.velocity[0] - want[0]).abs() < 1e-12,
        "{cmd:?} {want:?}"
    );
    assert!(
        (cmd.velocity[1] - want[1]).abs() < 1e-12,
        "{cmd:?} {want:?}"
    );
    assert!((cmd.spacing_factor - f).abs() < 1e-12);
    assert_eq!(cmd.step, 0);
}

#[test]
fn the_trackers_keep_alphahat_continuous_across_steps() {
    // One neighbour crossing the ray target->i from above (alphahat just
    // above 0) to below (just under 2 pi): continuous, the error stays
    // small and f stays near c; wrapped it would jump by 2 pi.
    let mut s = Server::new();
    let mut c = config(1);
    c.edges = Bounded::from_slice(&[Edge {
        weight: 1.0,
        spacing: 0.0,
    }])
    .unwrap();
    answer(&mut s, &HostMessage::Configure(c));
    let mut fs = Vec::new();
    for (k, y) in [0.01, -0.01].into_iter().enumerate() {
        let FirmwareMessage::Command(cmd) = answer(
            &mut s,
            &HostMessage::Measure(measurement(k as u32, &[[0.5, y]])),
        ) else {
            panic!()
        };
        fs.push(cmd.spacing_factor);
    }
    assert!(
        (fs[0] - 1.1).abs() < 0.01 && (fs[1] - 1.1).abs() < 0.01,
        "{fs:?}"
    );
    // Reconfiguring restarts the trackers: the second reading now starts in
    // [0, 2pi), far from 0, and f moves by about |mu| tanh(2pi).
    answer(&mut s, &HostMessage::Configure(c));
    let FirmwareMessage::Command(cmd) = answer(
        &mut s,
        &HostMessage::Measure(measurement(0, &[[0.5, -0.01]])),
    ) else {
        panic!()
    };
    assert!((cmd.spacing_factor - 0.1).abs() < 0.01, "{cmd:?}");
}

fn error_kind(m: FirmwareMessage) -> (ErrorKind, u32, u32) {
    match m {
        FirmwareMessage::Error(e) => (e.kind, e.detail, e.bad_frames),
        other => panic!("expected an error frame, got {other:?}"),
    }
}

#[test]
fn every_refusal_is_an_error_frame_and_counted() {
    let mut s = Server::new();
    let nb = [[-1.0, 1.0]];
    assert_eq!(
        error_kind(answer(&mut s, &HostMessage::Measure(measurement(0, &nb)))),
        (ErrorKind::NotConfigured, 0, 1)
    );
    let mut c = config(1);
    c.gains[0] = -0.5;
    assert_eq!(
        error_kind(answer(&mut s, &HostMessage::Configure(c))),
        (ErrorKind::BadConfig, message::ConfigField::Gains as u32, 2)
    );
    let mut c = config(1);
    c.compensate_hold = Some(100.0);
    assert_eq!(
        error_kind(answer(&mut s, &HostMessage::Configure(c))).0,
        ErrorKind::BadConfig
    );
    // More neighbours than the firmware holds: sent by a host that does
    // not check (the Bounded of a bigger capacity writes the same bytes).
    let edges: Vec<Edge> = (0..20)
        .map(|_| Edge {
            weight: 1.0,
            spacing: 0.0,
        })
        .collect();
    let big = Bounded::<Edge, 32>::from_slice(&edges).unwrap();
    let mut f = encode_vec(&(
        0u8,
        3u16,
        [0.5f64, 1.0, -1.0, 1.1],
        2.0f64,
        big,
        0u8,
        0u8,
        0u8,
        0u8,
    ));
    f.pop();
    assert_eq!(
        error_kind(answer_raw(&mut s, &mut f)),
        (ErrorKind::Capacity, 20, 4)
    );
    assert!(matches!(
        answer(&mut s, &HostMessage::Configure(config(1))),
        FirmwareMessage::Configured { .. }
    ));
    assert_eq!(
        error_kind(answer(
            &mut s,
            &HostMessage::Measure(measurement(0, &[[1.0, 0.0], [2.0, 0.0]]))
        )),
        (ErrorKind::BadMeasurement, 2, 5)
    );
    let mut m = measurement(0, &nb);
    m.target = [0.0, 0.0];
    assert_eq!(
        error_kind(answer(&mut s, &HostMessage::Measure(m))).0,
        ErrorKind::BadMeasurement
    );
    let mut bad = encode_vec(&HostMessage::Stats);
    bad.pop();
    bad[1] ^= 0x10;
    assert_eq!(error_kind(answer_raw(&mut s, &mut bad)).0, ErrorKind::Crc);
    let FirmwareMessage::Stats(st) = answer(&mut s, &HostMessage::Stats) else {
        panic!()
    };
    assert_eq!((st.received, st.bad, st.sent), (9, 7, 8));
}

proptest! {
    #[test]
    fn measurements_round_trip_bit_for_bit(
        step in any::<u32>(),
        raw in proptest::collection::vec(any::<u64>(), 5..5 + 2 * MAX_NEIGHBOURS),
    ) {
        let f = |k: usize| f64::from_bits(raw[k]);
        let neighbours: Vec<Pair> = (0..(raw.len() - 5) / 2)
            .map(|k| [f(5 + 2 * k), f(6 + 2 * k)])
            .collect();
        let m = Measurement {
            step,
            t: f(0),
            target: [f(1), f(2)],
            target_velocity: [f(3), f(4)],
            neighbours: Bounded::from_slice(&neighbours).unwrap(),
            heading: None,
        };
        let frame = encode_vec(&HostMessage::Measure(m));
        let Ok(HostMessage::Measure(back)) = decode_frame(&frame) else {
            panic!("decodes")
        };
        let bits = |p: &[Pair]| p.iter().flat_map(|q| [q[0].to_bits(), q[1].to_bits()]).collect::<Vec<_>>();
        prop_assert_eq!(back.step, step);
        prop_assert_eq!(back.t.to_bits(), m.t.to_bits());
        prop_assert_eq!(bits(&[back.target, back.target_velocity]), bits(&[m.target, m.target_velocity]));
        prop_assert_eq!(bits(back.neighbours.as_slice()), bits(&neighbours));
    }

    #[test]
    fn any_bytes_get_an_error_frame_never_a_panic(bytes in proptest::collection::vec(1u8..=255, 1..600)) {
        let mut s = Server::new();
        let mut b = bytes.clone();
        let reply = answer_raw(&mut s, &mut b);
        prop_assert!(matches!(reply, FirmwareMessage::Error(_)));
        prop_assert_eq!(s.stats().bad, 1);
    }
}
