//! What can go wrong in an authoring operation. Every message names the spline, knot, point,
//! stroke or joint concerned and says why, so a command-line tool can print it as one line after
//! the file and prim.

use curvenet_geom::SurfaceError;

/// Which end of a spline or stroke.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum End {
    /// The first knot (Bézier index 0, Catmull-Rom index 1).
    Start,
    /// The second knot (Bézier index 3, Catmull-Rom index 2).
    End,
}

impl std::fmt::Display for End {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            End::Start => "start",
            End::End => "end",
        })
    }
}

/// A broken invariant of a curvenet with bindings (see [`crate::BoundCurvenet::validate`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InvariantError {
    #[error("spline {spline} index {slot} = {point} is out of range for {points} points")]
    IndexOutOfRange {
        spline: usize,
        slot: usize,
        point: u32,
        points: usize,
    },
    #[error("points[{0}] is not finite")]
    NonFinitePoint(usize),
    #[error("point {0} is used by no spline")]
    UnusedPoint(u32),
    #[error("spline {spline} starts and ends at the same knot {knot}")]
    CollapsedSpline { spline: usize, knot: u32 },
    #[error(
        "point {point} is a tangent handle of spline {spline} and is also used by spline {other}; a handle belongs to one spline"
    )]
    SharedHandle {
        point: u32,
        spline: usize,
        other: usize,
    },
    #[error("spline {spline} uses point {point} twice")]
    RepeatedPoint { spline: usize, point: u32 },
    #[error("{what} has {len} entries for {points} points")]
    LengthMismatch {
        what: &'static str,
        len: usize,
        points: usize,
    },
    #[error("point {point} is bound to joint {joint}, out of range for {joints} joints")]
    JointOutOfRange {
        point: usize,
        joint: u32,
        joints: usize,
    },
    #[error(
        "point {point} has weight {weight} for joint {joint}; weights must be finite and positive"
    )]
    BadWeight {
        point: usize,
        joint: u32,
        weight: f32,
    },
    #[error("point {point} lists joint {joint} twice")]
    DuplicateJoint { point: usize, joint: u32 },
    #[error("the weights of point {point} add up to {sum}, not 1")]
    NotNormalised { point: usize, sum: f32 },
    #[error(
        "handle {handle} of spline {spline} is bound differently from its knot {knot}; tangents follow their knot"
    )]
    HandleNotFollowingKnot {
        handle: u32,
        knot: u32,
        spline: usize,
    },
    #[error("width of point {point} is {width}; widths must be finite and not negative")]
    BadWidth { point: usize, width: f32 },
    #[error("joint name {0:?} is listed twice")]
    DuplicateJointName(String),
}

/// Why an authoring operation refused to run. Nothing is modified when one is returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AuthorError {
    #[error(transparent)]
    Surface(#[from] SurfaceError),
    #[error(transparent)]
    Invalid(#[from] InvariantError),
    #[error(
        "stroke {stroke}: the {end} point is {distance} from the surface, farther than the tolerance {tolerance}"
    )]
    OffSurface {
        stroke: usize,
        end: End,
        distance: f32,
        tolerance: f32,
    },
    #[error("stroke {stroke}: both ends land on the same knot or point, which would collapse the spline")]
    DegenerateStroke { stroke: usize },
    #[error(
        "stroke {stroke}: at its {end} the chord runs along the surface normal, so it gives no tangent direction"
    )]
    NoTangent { stroke: usize, end: End },
    #[error("{what} is not finite")]
    NonFinite { what: &'static str },
    #[error("spline {spline} is out of range for {splines} splines")]
    SplineOutOfRange { spline: usize, splines: usize },
    #[error("point {point} is out of range for {points} points")]
    PointOutOfRange { point: u32, points: usize },
    #[error("point {point} is not a knot: it is the {end} tangent handle of spline {spline}")]
    NotAKnot { point: u32, spline: usize, end: End },
    #[error("merging needs at least two distinct knots, got {0}")]
    TooFewKnots(usize),
    #[error(
        "merging would collapse spline {spline}: both its knots {start} and {end} are being merged"
    )]
    CollapsesSpline { spline: usize, start: u32, end: u32 },
    #[error("spline {spline}: split parameter {t} is not strictly between 0 and 1")]
    ParameterOutOfRange { spline: usize, t: f32 },
    #[error("spline {spline}: the point nearest to the split position is the spline's {end} knot")]
    SplitAtEnd { spline: usize, end: End },
    /// A joint name that is neither a joint's path nor a suffix of one
    /// ([`crate::resolve_joint`]); `near` are the joints (full paths) it looks like.
    #[error("unknown joint {joint:?}{}", did_you_mean(near))]
    UnknownJoint { joint: String, near: Vec<String> },
    /// A joint name that ends more than one joint's path: `candidates` are their full paths.
    #[error("joint {joint:?} is ambiguous: it ends the paths of {}; give more of the path", candidates.join(", "))]
    AmbiguousJoint {
        joint: String,
        candidates: Vec<String>,
    },
    #[error("joint {joint:?} has weight {weight}; weights must be finite and not negative")]
    BadWeight { joint: String, weight: f32 },
    #[error("the weights add up to zero; bind to at least one joint with a positive weight")]
    ZeroWeights,
    #[error("the skin has no joint weight on mesh triangle {triangle} under the knot, so it cannot bind by the skin there")]
    NoSkinWeights { triangle: usize },
    #[error("joint {joint:?} mirrors to {mirrored:?}, which is not among the curvenet's joints")]
    UnmirroredJoint { joint: String, mirrored: String },
    #[error("the mirror plane's normal {0:?} has no direction")]
    BadPlane([f32; 3]),
    #[error("the curvenet would have more than 2^32 control points")]
    TooManyPoints,
}

/// `; did you mean A or B?` for the near names of an unknown joint (nothing without any).
fn did_you_mean(near: &[String]) -> String {
    match near {
        [] => String::new(),
        [one] => format!("; did you mean {one}?"),
        [rest @ .., last] => format!("; did you mean {} or {last}?", rest.join(", ")),
    }
}
