//! The CDR encoding against byte layouts computed by hand from the XCDR1
//! rules (each primitive aligned to its size from the body's start, strings
//! as a u32 length counting the NUL, sequences as a u32 count), and back.

use formctl_ros2::cdr::{CdrError, decode, encode};
use formctl_ros2::msg::*;

fn f64s(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

#[test]
fn pose_stamped_matches_the_hand_computed_layout() {
    let msg = PoseStamped {
        header: Header {
            stamp: Time {
                sec: 7,
                nanosec: 250_000_000,
            },
            frame_id: "world".into(),
        },
        pose: Pose {
            position: Point {
                x: 1.5,
                y: -2.0,
                z: 0.0,
            },
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.6,
                w: 0.8,
            },
        },
    };
    let mut expected = vec![0x00, 0x01, 0x00, 0x00]; // CDR_LE
    expected.extend(7i32.to_le_bytes()); // body 0: sec
    expected.extend(250_000_000u32.to_le_bytes()); // 4: nanosec
    expected.extend(6u32.to_le_bytes()); // 8: "world" + NUL
    expected.extend(b"world\0"); // 12..18
    expected.extend([0u8; 6]); // 18..24: the doubles align to 8
    expected.extend(f64s(&[1.5, -2.0, 0.0, 0.0, 0.0, 0.6, 0.8])); // 24..80
    let bytes = encode(&msg).unwrap();
    assert_eq!(bytes.len(), 84);
    assert_eq!(bytes, expected);
    assert_eq!(decode::<PoseStamped>(&bytes).unwrap(), msg);
}

#[test]
fn twist_stamped_and_odometry_lengths_follow_the_rules() {
    // Twist: six doubles, no padding.
    let t = Twist {
        linear: Vector3 {
            x: 0.1,
            y: 0.0,
            z: 0.0,
        },
        angular: Vector3 {
            x: 0.0,
            y: 0.0,
            z: -0.3,
        },
    };
    let bytes = encode(&t).unwrap();
    assert_eq!(bytes[4..], f64s(&[0.1, 0.0, 0.0, 0.0, 0.0, -0.3])[..]);
    // TwistStamped, frame "": 8 (stamp) + 4 (length 1) + 1 (NUL), padded
    // to 16, then 48 bytes.
    let ts = TwistStamped {
        header: Header::default(),
        twist: t,
    };
    let bytes = encode(&ts).unwrap();
    assert_eq!(bytes.len(), 4 + 16 + 48);
    assert_eq!(bytes[4 + 8..4 + 16], [1, 0, 0, 0, 0, 0, 0, 0]);
    assert_eq!(decode::<TwistStamped>(&bytes).unwrap(), ts);
    // Odometry, frames "world" and "r1": 8 + 4 + 6 = 18, child length at
    // 20 (aligned to 4), "r1\0" to 27, padded to 32; pose 56 + 288,
    // twist 48 + 288 (the fixed arrays carry no length).
    let mut odom = Odometry {
        header: Header {
            stamp: Time::default(),
            frame_id: "world".into(),
        },
        child_frame_id: "r1".into(),
        ..Odometry::default()
    };
    odom.pose.covariance.0[35] = 0.01;
    let bytes = encode(&odom).unwrap();
    assert_eq!(bytes.len(), 4 + 32 + 56 + 288 + 48 + 288);
    assert_eq!(bytes[4 + 20..4 + 27], [3, 0, 0, 0, b'r', b'1', 0]);
    assert_eq!(decode::<Odometry>(&bytes).unwrap(), odom);
}

#[test]
fn markers_round_trip_and_bad_headers_are_refused() {
    let mut m = Marker {
        ns: "edges".into(),
        id: 3,
        r#type: Marker::LINE_LIST,
        frame_locked: true,
        ..Marker::default()
    };
    m.points = vec![
        Point {
            x: 1.0,
            y: 2.0,
            z: 0.0
        };
        3
    ];
    m.texture.data = vec![1, 2, 3];
    m.uv_coordinates = vec![UVCoordinate { u: 0.5, v: 0.25 }];
    let array = MarkerArray {
        markers: vec![m.clone(), m],
    };
    let bytes = encode(&array).unwrap();
    assert_eq!(decode::<MarkerArray>(&bytes).unwrap(), array);
    let mut big_endian = bytes.clone();
    big_endian[1] = 0x00;
    assert!(matches!(
        decode::<MarkerArray>(&big_endian),
        Err(CdrError::Encapsulation(_))
    ));
    assert!(matches!(
        decode::<Twist>(&bytes[..3]),
        Err(CdrError::Short(3))
    ));
    assert!(decode::<PoseStamped>(&bytes[..20]).is_err());
}
