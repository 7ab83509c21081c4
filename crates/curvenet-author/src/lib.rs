//! Authoring curvenets: the editing operations of the Maya curvenet tool (Stotz 2024, the thesis
//! in `shared/reference/maya-curvenet-thesis.txt`) on plain data, against a
//! [`curvenet_geom::Surface`].
//!
//! The unit of work is a [`BoundCurvenet`]: a [`curvenet_model::Curvenet`] (a pool of control
//! points in the projection pose plus four indices per cubic spline), the joint binding of every
//! control point ([`PointInfluences`], UsdSkel's model: a few weighted joints per point) and every
//! point's display width (the `widths` a USD viewer draws the control spheres with). Splines
//! connect only where they share a knot index. Knots are a spline's ends (Bézier slots 0 and 3,
//! Catmull-Rom 1 and 2); the other two slots are the spline's tangent handles (for Catmull-Rom,
//! the outer control points, which set the tangents at the knots). A handle belongs to one spline
//! and follows its knot's binding; [`BoundCurvenet::validate`] lists every invariant.
//!
//! Every operation returns `Result<_, AuthorError>`, whose messages name the stroke, spline, knot
//! or joint and say why; an operation that fails leaves the curvenet exactly as it was (each one
//! works on a copy and keeps it only once it has validated). Operations that add splines append
//! them, so existing spline and point indices stay valid; operations that remove points or
//! splines (delete, merge) compact the indices and return a [`Remap`] from old to new, which a
//! caller holding knot indices (e.g. animator adjustments) applies to them.
//!
//! # Operations and where they come from
//!
//! * **Draw** ([`BoundCurvenet::draw`], thesis §3.2 and §4.2.3) — a spline from two points, each
//!   snapped to its closest surface point. The thesis computes each inner control point from the
//!   outer one and the face normal there: the other end is projected onto the plane through this
//!   end perpendicular to the normal (Hessian normal form, eq. 3.4–3.7), and the handle goes a
//!   third of the chord's length toward that projection. So the curve leaves each end tangent to
//!   the surface and stays near it. We use the smooth (interpolated vertex) normal, which does not
//!   jump between faces. Many strokes can be drawn in one call, for scripted rigs. With merging
//!   on, an end that lands within a knot's handle radius reuses that knot (algorithm 9 finds the
//!   closest existing knot within the threshold; algorithm 11 reuses its cluster). Catmull-Rom
//!   curvenets put every control point on the surface: the outer points are the chord reflected
//!   in each end's tangent plane (a chord's length before the start and after the end) and snapped
//!   to the surface. The curve then leaves the ends exactly tangent where the surface is flat;
//!   where it curves, the end tangents tilt towards the surface by an angle that grows quickly
//!   with how far the surface turns between the knots (measured on a cylinder: 0.6° for a
//!   stroke over 23° of turn, 2° over 34°, 6.6° over 57°, 17.5° over a quarter turn), so draw
//!   Catmull-Rom strokes short on curved parts or use Bézier, whose tangents are exact.
//! * **Handle sizing** ([`HandleSizing`], algorithm 5) — a knot's control radius, which is also
//!   its merge threshold. Algorithm 5 derives it from a ratio of areas and a fixed floor, so it
//!   does not scale with the mesh; the default is half the local edge length, which does.
//! * **Split** ([`BoundCurvenet::split`], algorithms 6 and 7) — at a parameter or at the curve
//!   point nearest a position. The thesis deletes the curve and draws two new ones through the
//!   new point; we split exactly (de Casteljau), so the two halves trace the original curve, then
//!   move the new knot onto the surface with its two handles, keeping it smooth.
//! * **Delete** ([`BoundCurvenet::delete_splines`], algorithm 10) — control points no other spline
//!   uses go with the spline; shared knots stay; indices are compacted and a [`Remap`] returned.
//! * **Merge knots** ([`BoundCurvenet::merge_knots`], algorithm 12) — the knots' mean, moved onto
//!   the surface; the splines re-pointed to it, each handle carried by its knot's displacement.
//!   Refused when it would collapse a spline.
//! * **Separate a knot** ([`BoundCurvenet::separate_knot`], algorithm 13) — one copy per spline.
//! * **Slide a knot** ([`BoundCurvenet::slide_knot`], §4.2.4's "live" mesh) — move, re-project,
//!   carry the handles and turn them into the new tangent plane.
//! * **Mirror** ([`BoundCurvenet::mirror_splines`], [`BoundCurvenet::reflect`]; further work in the
//!   thesis' conclusion) — across a [`Plane`], sharing knots on the plane, with bindings mapped by
//!   [`mirror_joint_name`].
//! * **Bind** ([`BoundCurvenet::bind_knots`], §4.2.6) — one or several weighted joints per knot,
//!   normalised; handles follow their knot. One joint at weight 1 is the thesis' parent
//!   constraint. Joints are named as riggers type them ([`resolve_joint`]): a UsdSkel joint path,
//!   the joint's own name, or any unique suffix of its path.

pub mod bind;
pub mod draw;
pub mod edit;
pub mod error;
pub mod influences;
pub mod joint_names;
pub mod mirror;
pub mod net;
pub mod sizing;
pub mod skin;
pub mod split;

pub use edit::Merged;
pub use error::{AuthorError, End, InvariantError};
pub use influences::{mirror_joint_name, Influence, PointInfluences};
pub use joint_names::{resolve_joint, search_joints};
pub use mirror::{Mirrored, Plane};
pub use net::{empty_curvenet, handle_slot, knot_slot, BoundCurvenet, Remap, Role};
pub use sizing::{HandleSizing, Options, SnapTolerance};
pub use skin::SkinSampler;
pub use split::{nearest_parameter, Split, SplitAt};

#[cfg(test)]
mod tests;
