//! The ROS 2 messages formctl reads and writes, one Rust type each, with
//! the field order of the `.msg` definitions (Jazzy's): serde's derived
//! order *is* the CDR layout. Each type knows its ROS name and its
//! `ros2msg` definition ([`RosMessage`]); [`schema`] joins a definition
//! with those of every type it uses, as MCAP's `ros2msg` schemas and
//! `ros2 bag record` store them.

use serde::de::{self, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A ROS 2 message type: its name (`pkg/msg/Name`) and definition.
pub trait RosMessage: Serialize + for<'de> Deserialize<'de> {
    /// `pkg/msg/Name`, as rosbag2 and MCAP name it.
    const NAME: &'static str;

    /// The package (`geometry_msgs`).
    fn package() -> &'static str {
        Self::NAME.split('/').next().unwrap_or_default()
    }

    /// The bare type name (`PoseStamped`).
    fn type_name() -> &'static str {
        Self::NAME.rsplit('/').next().unwrap_or_default()
    }

    /// The DDS type name ROS 2's rmw layers use:
    /// `geometry_msgs::msg::dds_::PoseStamped_`.
    fn dds_type_name() -> String {
        format!("{}::msg::dds_::{}_", Self::package(), Self::type_name())
    }
}

/// builtin_interfaces/Time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, `0..1e9`.
    pub nanosec: u32,
}

impl Time {
    /// The time `ns` nanoseconds after zero.
    pub fn from_nanos(ns: u64) -> Self {
        Time {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// `t` seconds (finite, `>= 0`), rounded to the nanosecond.
    pub fn from_seconds(t: f64) -> Self {
        Time::from_nanos(nanos(t))
    }

    /// Nanoseconds after zero (negative stamps count as 0).
    pub fn nanos(&self) -> u64 {
        (self.sec.max(0) as u64) * 1_000_000_000 + u64::from(self.nanosec)
    }

    /// Seconds.
    pub fn seconds(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// `t` seconds as whole nanoseconds (rounded; negative and NaN give 0).
pub fn nanos(t: f64) -> u64 {
    if t > 0.0 { (t * 1e9).round() as u64 } else { 0 }
}

/// builtin_interfaces/Duration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds.
    pub nanosec: u32,
}

/// std_msgs/Header.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// When.
    pub stamp: Time,
    /// The frame the data is expressed in.
    pub frame_id: String,
}

/// geometry_msgs/Point.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// geometry_msgs/Vector3.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// geometry_msgs/Quaternion (`w` first would be wrong: ROS orders x, y,
/// z, w).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion::yaw(0.0)
    }
}

impl Quaternion {
    /// The rotation by `theta` about z: `(0, 0, sin(theta/2), cos(theta/2))`.
    pub fn yaw(theta: f64) -> Self {
        let (s, c) = libm::sincos(0.5 * theta);
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }

    /// The heading about z in `(-pi, pi]`:
    /// `atan2(2 (w z + x y), 1 - 2 (y^2 + z^2))`.
    pub fn to_yaw(&self) -> f64 {
        libm::atan2(
            2.0 * (self.w * self.z + self.x * self.y),
            1.0 - 2.0 * (self.y * self.y + self.z * self.z),
        )
    }
}

/// geometry_msgs/Pose.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

impl Pose {
    /// A planar pose: `(x, y, 0)` with heading `theta`.
    pub fn planar(x: f64, y: f64, theta: f64) -> Self {
        Pose {
            position: Point { x, y, z: 0.0 },
            orientation: Quaternion::yaw(theta),
        }
    }
}

/// geometry_msgs/PoseStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

/// geometry_msgs/Twist.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}

/// geometry_msgs/TwistStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TwistStamped {
    pub header: Header,
    pub twist: Twist,
}

/// A row-major 6x6 covariance, `float64[36]` (serde's arrays stop at 32,
/// so the fixed array is (de)serialised here: 36 doubles, no length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Covariance([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Values;
        impl<'de> Visitor<'de> for Values {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 doubles")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance, A::Error> {
                let mut c = [0.0; 36];
                for (k, slot) in c.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(k, &self))?;
                }
                Ok(Covariance(c))
            }
        }
        d.deserialize_tuple(36, Values)
    }
}

/// geometry_msgs/PoseWithCovariance.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    pub covariance: Covariance,
}

/// geometry_msgs/TwistWithCovariance.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    pub covariance: Covariance,
}

/// nav_msgs/Odometry.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}

/// geometry_msgs/Transform.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// geometry_msgs/TransformStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

/// tf2_msgs/TFMessage.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TFMessage {
    pub transforms: Vec<TransformStamped>,
}

/// std_msgs/ColorRGBA.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRGBA {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}

/// sensor_msgs/CompressedImage (a marker's texture; empty here).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    pub format: String,
    pub data: Vec<u8>,
}

/// visualization_msgs/UVCoordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UVCoordinate {
    pub u: f32,
    pub v: f32,
}

/// visualization_msgs/MeshFile.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    pub filename: String,
    pub data: Vec<u8>,
}

/// visualization_msgs/Marker (Jazzy's fields).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    pub header: Header,
    pub ns: String,
    pub id: i32,
    pub r#type: i32,
    pub action: i32,
    pub pose: Pose,
    pub scale: Vector3,
    pub color: ColorRGBA,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub points: Vec<Point>,
    pub colors: Vec<ColorRGBA>,
    pub texture_resource: String,
    pub texture: CompressedImage,
    pub uv_coordinates: Vec<UVCoordinate>,
    pub text: String,
    pub mesh_resource: String,
    pub mesh_file: MeshFile,
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    /// `type`: a sphere.
    pub const SPHERE: i32 = 2;
    /// `type`: a cylinder (a flat disc with a small `scale.z`).
    pub const CYLINDER: i32 = 3;
    /// `type`: line segments, two points each.
    pub const LINE_LIST: i32 = 5;
    /// `type`: spheres at `points`.
    pub const SPHERE_LIST: i32 = 7;
    /// `action`: add or modify.
    pub const ADD: i32 = 0;
}

/// visualization_msgs/MarkerArray.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    pub markers: Vec<Marker>,
}

/// std_msgs/MultiArrayDimension.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    pub label: String,
    pub size: u32,
    pub stride: u32,
}

/// std_msgs/MultiArrayLayout.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    pub dim: Vec<MultiArrayDimension>,
    pub data_offset: u32,
}

/// std_msgs/Float64MultiArray: the formation's errors (see
/// [`crate::run_mcap`] for the layout).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Float64MultiArray {
    pub layout: MultiArrayLayout,
    pub data: Vec<f64>,
}

macro_rules! ros_names {
    ($($t:ty => $name:literal),* $(,)?) => {
        $(impl RosMessage for $t { const NAME: &'static str = $name; })*
    };
}

ros_names! {
    PoseStamped => "geometry_msgs/msg/PoseStamped",
    Twist => "geometry_msgs/msg/Twist",
    TwistStamped => "geometry_msgs/msg/TwistStamped",
    Odometry => "nav_msgs/msg/Odometry",
    TFMessage => "tf2_msgs/msg/TFMessage",
    MarkerArray => "visualization_msgs/msg/MarkerArray",
    Float64MultiArray => "std_msgs/msg/Float64MultiArray",
}

/// The `.msg` definitions of every type above (Jazzy's fields, comments
/// left out; the constants formctl uses kept), keyed `pkg/Name`.
const DEFINITIONS: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"),
    ("builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n"),
    (
        "std_msgs/Header",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
    ),
    (
        "std_msgs/ColorRGBA",
        "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    ),
    (
        "std_msgs/MultiArrayDimension",
        "string label\nuint32 size\nuint32 stride\n",
    ),
    (
        "std_msgs/MultiArrayLayout",
        "MultiArrayDimension[] dim\nuint32 data_offset\n",
    ),
    (
        "std_msgs/Float64MultiArray",
        "MultiArrayLayout layout\nfloat64[] data\n",
    ),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    (
        "geometry_msgs/Quaternion",
        "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    ),
    (
        "geometry_msgs/Pose",
        "Point position\nQuaternion orientation\n",
    ),
    (
        "geometry_msgs/PoseStamped",
        "std_msgs/Header header\nPose pose\n",
    ),
    ("geometry_msgs/Twist", "Vector3 linear\nVector3 angular\n"),
    (
        "geometry_msgs/TwistStamped",
        "std_msgs/Header header\nTwist twist\n",
    ),
    (
        "geometry_msgs/PoseWithCovariance",
        "Pose pose\nfloat64[36] covariance\n",
    ),
    (
        "geometry_msgs/TwistWithCovariance",
        "Twist twist\nfloat64[36] covariance\n",
    ),
    (
        "geometry_msgs/Transform",
        "Vector3 translation\nQuaternion rotation\n",
    ),
    (
        "geometry_msgs/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
    ),
    (
        "nav_msgs/Odometry",
        "std_msgs/Header header\nstring child_frame_id\n\
         geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
    ),
    (
        "tf2_msgs/TFMessage",
        "geometry_msgs/TransformStamped[] transforms\n",
    ),
    (
        "sensor_msgs/CompressedImage",
        "std_msgs/Header header\nstring format\nuint8[] data\n",
    ),
    ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n"),
    (
        "visualization_msgs/MeshFile",
        "string filename\nuint8[] data\n",
    ),
    (
        "visualization_msgs/Marker",
        "int32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_LIST=5\nint32 SPHERE_LIST=7\n\
         int32 ADD=0\n\
         std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
         geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
         builtin_interfaces/Duration lifetime\nbool frame_locked\n\
         geometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\n\
         string texture_resource\nsensor_msgs/CompressedImage texture\n\
         UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\n\
         MeshFile mesh_file\nbool mesh_use_embedded_materials\n",
    ),
    ("visualization_msgs/MarkerArray", "Marker[] markers\n"),
];

const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

fn definition(name: &str) -> Option<&'static str> {
    DEFINITIONS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, d)| *d)
}

/// The message types a definition's fields use, `pkg/Name`, in order
/// (a bare name is of the definition's own package).
fn field_types<'a>(package: &'a str, text: &'a str) -> impl Iterator<Item = String> + 'a {
    text.lines().filter_map(move |line| {
        let mut words = line.split_whitespace();
        let ty = words.next()?;
        let field = words.next()?;
        if field.contains('=') {
            return None; // a constant
        }
        let base = ty.split('[').next()?;
        if PRIMITIVES.contains(&base) {
            None
        } else if base.contains('/') {
            Some(base.to_string())
        } else {
            Some(format!("{package}/{base}"))
        }
    })
}

/// The `ros2msg` schema of `pkg/msg/Name`: its definition, then each type
/// it uses (depth first, once each) after a line of 80 `=` and
/// `MSG: pkg/Name`, as rosbag2 stores them. `None` for a type not listed
/// here (or one that uses such a type).
pub fn schema(name: &str) -> Option<String> {
    let top = name.replacen("/msg/", "/", 1);
    let mut used = Vec::new();
    collect_used(&top, &top, &mut used)?;
    let mut out = definition(&top)?.to_string();
    for ty in &used {
        out.push_str(&"=".repeat(80));
        out.push_str("\nMSG: ");
        out.push_str(ty);
        out.push('\n');
        out.push_str(definition(ty)?);
    }
    Some(out)
}

/// Appends to `used` every type `ty` uses, depth first, skipping `top`
/// and those already there.
fn collect_used(ty: &str, top: &str, used: &mut Vec<String>) -> Option<()> {
    let package = ty.split('/').next()?;
    for t in field_types(package, definition(ty)?) {
        if t != top && !used.contains(&t) {
            used.push(t.clone());
            collect_used(&t, top, used)?;
        }
    }
    Some(())
}

/// The schema of message type `M`.
pub fn schema_of<M: RosMessage>() -> String {
    schema(M::NAME).unwrap_or_else(|| panic!("no definition of {}", M::NAME))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_schema_resolves_each_used_type_once() {
        for name in [
            PoseStamped::NAME,
            Twist::NAME,
            TwistStamped::NAME,
            Odometry::NAME,
            TFMessage::NAME,
            MarkerArray::NAME,
            Float64MultiArray::NAME,
        ] {
            let s = schema(name).expect(name);
            let mut listed: Vec<&str> = s.lines().filter_map(|l| l.strip_prefix("MSG: ")).collect();
            let n = listed.len();
            listed.sort();
            listed.dedup();
            assert_eq!(listed.len(), n, "{name}: a type listed twice");
        }
        let s = schema(MarkerArray::NAME).unwrap();
        for used in [
            "visualization_msgs/Marker",
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "builtin_interfaces/Duration",
            "sensor_msgs/CompressedImage",
            "visualization_msgs/MeshFile",
            "geometry_msgs/Point",
        ] {
            assert!(s.contains(&format!("\nMSG: {used}\n")), "{used} missing");
        }
        assert!(schema("geometry_msgs/msg/Nothing").is_none());
    }

    #[test]
    fn dds_names_follow_the_rmw_convention() {
        assert_eq!(
            PoseStamped::dds_type_name(),
            "geometry_msgs::msg::dds_::PoseStamped_"
        );
        assert_eq!(Twist::dds_type_name(), "geometry_msgs::msg::dds_::Twist_");
    }

    #[test]
    fn yaw_quaternion_round_trips() {
        for k in -20..=20 {
            let theta = k as f64 * 0.157;
            let back = Quaternion::yaw(theta).to_yaw();
            let wrapped = libm::atan2(libm::sin(theta), libm::cos(theta));
            assert!((back - wrapped).abs() < 1e-15, "{theta}: {back}");
        }
    }
}
