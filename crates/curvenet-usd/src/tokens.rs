//! Every property name, metadata key and token value the crate reads or writes, in one place, and
//! the mappings between the model's enums and their tokens.
//!
//! Names are spelled here once so that a reader, a writer and a diagnostic cannot disagree about
//! them; `crate::schema`'s tests hold the curvenet names to the generated schema.

use curvenet_geom::{Boundary, Scheme, TagArray, TriangleRule};
use curvenet_model::{Basis, DeformerMethod, Param, RestPose, SkinningMethod};

// The curvenet schema (`Curvenet`, `CurvenetAdjustment`).
pub const SPLINE_INDICES: &str = "curvenet:splineIndices";
pub const BASIS: &str = "curvenet:basis";
pub const SAMPLES_PER_SPLINE: &str = "curvenet:samplesPerSpline";
pub const DEFORMER: &str = "curvenet:deformer";
pub const REST_POSE: &str = "curvenet:restPose";
pub const ORDER: &str = "curvenet:order";
pub const ENVELOPE: &str = "curvenet:envelope";
pub const SURFACE_TOLERANCE: &str = "curvenet:surfaceTolerance";
/// Relationship: the Mesh the curvenet profiles.
pub const SURFACE: &str = "curvenet:surface";
pub const PROFILE_DROPOFF_DISTANCE: &str = "curvenet:profile:dropoffDistance";
pub const PROFILE_LAMBDA: &str = "curvenet:profile:lambda";
pub const WIRE_DROPOFF_DISTANCE: &str = "curvenet:wire:dropoffDistance";
pub const WIRE_SPLINE_DROPOFF_DISTANCES: &str = "curvenet:wire:splineDropoffDistances";
pub const WIRE_SCALE: &str = "curvenet:wire:scale";
pub const WIRE_SPLINE_SCALES: &str = "curvenet:wire:splineScales";
pub const WIRE_ROTATION: &str = "curvenet:wire:rotation";
pub const WIRE_TENSION: &str = "curvenet:wire:tension";
pub const WIRE_CROSSING_EFFECT: &str = "curvenet:wire:crossingEffect";
pub const WIRE_LOCAL_INFLUENCE: &str = "curvenet:wire:localInfluence";
/// Relationship: the Curvenet an adjustment moves a knot of.
pub const ADJUST_CURVENET: &str = "curvenet:adjust:curvenet";
pub const ADJUST_KNOT: &str = "curvenet:adjust:knot";

// UsdGeom.
pub const POINTS: &str = "points";
pub const EXTENT: &str = "extent";
/// UsdGeomModelAPI's cached bounds of a model, per purpose.
pub const EXTENTS_HINT: &str = "extentsHint";
pub const WIDTHS: &str = "widths";
pub const PURPOSE: &str = "purpose";
pub const VISIBILITY: &str = "visibility";
/// An intrinsic shape's axis (Cylinder, Cone, Capsule, Plane).
pub const AXIS: &str = "axis";
pub const NORMALS: &str = "normals";
pub const PRIMVARS_NORMALS: &str = "primvars:normals";
pub const VELOCITIES: &str = "velocities";
pub const ACCELERATIONS: &str = "accelerations";
pub const XFORM_OP_ORDER: &str = "xformOpOrder";
pub const XFORM_OP_TRANSFORM: &str = "xformOp:transform";
/// The three xformOps an adjustment's controls are keyed on (`UsdGeomXformOp` names).
pub const XFORM_OP_TRANSLATE: &str = "xformOp:translate";
pub const XFORM_OP_ROTATE_XYZ: &str = "xformOp:rotateXYZ";
pub const XFORM_OP_SCALE: &str = "xformOp:scale";
pub const FACE_VERTEX_COUNTS: &str = "faceVertexCounts";
pub const FACE_VERTEX_INDICES: &str = "faceVertexIndices";
/// A BasisCurves' or NurbsCurves' vertices per curve: its topology.
pub const CURVE_VERTEX_COUNTS: &str = "curveVertexCounts";
pub const SUBDIVISION_SCHEME: &str = "subdivisionScheme";
pub const INTERPOLATE_BOUNDARY: &str = "interpolateBoundary";
pub const TRIANGLE_SUBDIVISION_RULE: &str = "triangleSubdivisionRule";
pub const ORIENTATION: &str = "orientation";
pub const LEFT_HANDED: &str = "leftHanded";
pub const CREASE_INDICES: &str = "creaseIndices";
pub const CREASE_LENGTHS: &str = "creaseLengths";
pub const CREASE_SHARPNESSES: &str = "creaseSharpnesses";
pub const CORNER_INDICES: &str = "cornerIndices";
pub const CORNER_SHARPNESSES: &str = "cornerSharpnesses";
pub const HOLE_INDICES: &str = "holeIndices";
/// `GeomSubset.elementType` and `GeomSubset.indices`.
pub const ELEMENT_TYPE: &str = "elementType";
pub const SUBSET_INDICES: &str = "indices";
pub const ELEMENT_FACE: &str = "face";

// Primvars: the namespace, the indexed form and their metadata.
pub const PRIMVARS_PREFIX: &str = "primvars:";
/// What an indexed primvar's index array appends to its name.
pub const INDICES_SUFFIX: &str = ":indices";
pub const INTERPOLATION: &str = "interpolation";
pub const ELEMENT_SIZE: &str = "elementSize";
pub const CONSTANT: &str = "constant";
pub const UNIFORM: &str = "uniform";
pub const VERTEX: &str = "vertex";
pub const VARYING: &str = "varying";
pub const FACE_VARYING: &str = "faceVarying";

// UsdSkel.
pub const SKEL_BINDING_API: &str = "SkelBindingAPI";
pub const SKEL_SKELETON: &str = "skel:skeleton";
pub const SKEL_JOINTS: &str = "skel:joints";
pub const SKEL_ANIMATION_SOURCE: &str = "skel:animationSource";
pub const SKEL_BLEND_SHAPES: &str = "skel:blendShapes";
/// Relationship: the BlendShape prims, one per `skel:blendShapes` name.
pub const SKEL_BLEND_SHAPE_TARGETS: &str = "skel:blendShapeTargets";
pub const SKINNING_METHOD: &str = "primvars:skel:skinningMethod";
pub const JOINT_INDICES: &str = "primvars:skel:jointIndices";
pub const JOINT_WEIGHTS: &str = "primvars:skel:jointWeights";
pub const GEOM_BIND_TRANSFORM: &str = "primvars:skel:geomBindTransform";
/// `Skeleton` and `SkelAnimation` properties.
pub const JOINTS: &str = "joints";
pub const BIND_TRANSFORMS: &str = "bindTransforms";
pub const REST_TRANSFORMS: &str = "restTransforms";
pub const TRANSLATIONS: &str = "translations";
pub const ROTATIONS: &str = "rotations";
pub const SCALES: &str = "scales";
pub const BLEND_SHAPES: &str = "blendShapes";
pub const BLEND_SHAPE_WEIGHTS: &str = "blendShapeWeights";
/// `BlendShape` properties; an inbetween is an attribute named with the prefix, its normal
/// offsets the same name with the suffix, its weight in the `weight` metadata.
pub const OFFSETS: &str = "offsets";
pub const NORMAL_OFFSETS: &str = "normalOffsets";
pub const POINT_INDICES: &str = "pointIndices";
pub const INBETWEENS_PREFIX: &str = "inbetweens:";
pub const NORMAL_OFFSETS_SUFFIX: &str = ":normalOffsets";
pub const WEIGHT: &str = "weight";

// Prim type names.
pub const MESH: &str = "Mesh";
pub const SKELETON: &str = "Skeleton";
pub const SKEL_ANIMATION: &str = "SkelAnimation";
pub const SKEL_ROOT: &str = "SkelRoot";
pub const XFORM: &str = "Xform";
pub const BLEND_SHAPE: &str = "BlendShape";
pub const GEOM_SUBSET: &str = "GeomSubset";

/// The concrete prim types of usd-core's schemas (and ours) that derive from UsdGeomImageable.
/// UsdSkel does not look below any other prim when it finds what a SkelRoot skins: a typeless
/// prim, a Material or an unknown type cuts off its subtree (checked against usd-core 26.11).
/// openusd has no schema registry to ask `IsA<UsdGeomImageable>`, hence the list.
#[rustfmt::skip]
pub const IMAGEABLE_TYPES: &[&str] = &[
    // UsdGeom
    "Scope", "Xform", "Mesh", "TetMesh", "Points", "BasisCurves", "NurbsCurves", "HermiteCurves",
    "NurbsPatch", "Sphere", "Cube", "Cylinder", "Cylinder_1", "Cone", "Capsule", "Capsule_1",
    "Plane", "PointInstancer", "Camera",
    // UsdSkel
    "SkelRoot", "Skeleton",
    // UsdLux
    "DistantLight", "DomeLight", "DomeLight_1", "RectLight", "SphereLight", "CylinderLight",
    "DiskLight", "GeometryLight", "PortalLight", "PluginLight", "LightFilter",
    "PluginLightFilter",
    // UsdVol, UsdProc, UsdMedia
    "Volume", "OpenVDBAsset", "Field3DAsset", "GenerativeProcedural", "SpatialAudio",
    // curvenet
    "Curvenet", "CurvenetAdjustment",
];

/// The point-based types among [`BOUNDABLE_TYPES`] besides Mesh and Curvenet, which the reader
/// knows in full.
pub const OTHER_POINT_BASED_TYPES: &[&str] = &[
    "TetMesh",
    "Points",
    "BasisCurves",
    "NurbsCurves",
    "HermiteCurves",
    "NurbsPatch",
];

/// The concrete types that derive from UsdGeomBoundable: what UsdSkel skins (all but the
/// Skeleton, which UsdSkel excludes). The point-based ones among them have their points skinned.
#[rustfmt::skip]
pub const BOUNDABLE_TYPES: &[&str] = &[
    "Mesh", "TetMesh", "Points", "BasisCurves", "NurbsCurves", "HermiteCurves", "NurbsPatch",
    "Sphere", "Cube", "Cylinder", "Cylinder_1", "Cone", "Capsule", "Capsule_1", "Plane",
    "PointInstancer", "Volume", "GenerativeProcedural", "Curvenet",
];

// Layer metadata.
pub const UP_AXIS: &str = "upAxis";
pub const METERS_PER_UNIT: &str = "metersPerUnit";

/// An enum whose values are a token-valued property's allowed tokens.
pub trait UsdToken: Sized + Copy + PartialEq + 'static {
    /// Every value with its token.
    const TOKENS: &'static [(Self, &'static str)];

    fn token(self) -> &'static str;

    /// The value `token` names, `None` for a token the property does not allow.
    fn from_token(token: &str) -> Option<Self> {
        Self::TOKENS
            .iter()
            .find(|(_, t)| *t == token)
            .map(|(v, _)| *v)
    }
}

/// Implements [`UsdToken`] from one table; `token` is an exhaustive match, so a new variant
/// without a token does not compile.
macro_rules! usd_tokens {
    ($(#[$doc:meta])* $ty:ident { $($variant:ident => $token:literal),+ $(,)? }) => {
        $(#[$doc])*
        impl UsdToken for $ty {
            const TOKENS: &'static [(Self, &'static str)] = &[$(($ty::$variant, $token)),+];

            fn token(self) -> &'static str {
                match self {
                    $($ty::$variant => $token),+
                }
            }
        }
    };
}

usd_tokens!(
    /// `curvenet:basis`.
    Basis { Bezier => "bezier", CatmullRom => "catmullRom" }
);
usd_tokens!(
    /// `curvenet:deformer`.
    DeformerMethod { Profile => "profile", Wire => "wire" }
);
usd_tokens!(
    /// `primvars:skel:skinningMethod`.
    SkinningMethod { ClassicLinear => "classicLinear", DualQuaternion => "dualQuaternion" }
);
usd_tokens!(
    /// `curvenet:restPose`.
    RestPose { Projection => "projection", Preceding => "preceding" }
);
usd_tokens!(
    /// `subdivisionScheme`.
    Scheme {
        CatmullClark => "catmullClark",
        Loop => "loop",
        Bilinear => "bilinear",
        None => "none",
    }
);
usd_tokens!(
    /// `interpolateBoundary`.
    Boundary { EdgeAndCorner => "edgeAndCorner", EdgeOnly => "edgeOnly", None => "none" }
);
usd_tokens!(
    /// `triangleSubdivisionRule`.
    TriangleRule { CatmullClark => "catmullClark", Smooth => "smooth" }
);

/// The `Mesh` property that holds a crease or corner array.
pub fn tag_array(a: TagArray) -> &'static str {
    match a {
        TagArray::CreaseIndices => CREASE_INDICES,
        TagArray::CreaseLengths => CREASE_LENGTHS,
        TagArray::CreaseSharpnesses => CREASE_SHARPNESSES,
        TagArray::CornerIndices => CORNER_INDICES,
        TagArray::CornerSharpnesses => CORNER_SHARPNESSES,
    }
}

/// The `Curvenet` property that holds `p`.
pub fn param_property(p: Param) -> &'static str {
    match p {
        Param::Points => POINTS,
        Param::SplineIndices => SPLINE_INDICES,
        Param::Basis => BASIS,
        Param::SamplesPerSpline => SAMPLES_PER_SPLINE,
        Param::Deformer => DEFORMER,
        Param::RestPose => REST_POSE,
        Param::Order => ORDER,
        Param::Envelope => ENVELOPE,
        Param::SurfaceTolerance => SURFACE_TOLERANCE,
        Param::ProfileDropoffDistance => PROFILE_DROPOFF_DISTANCE,
        Param::WireDropoffDistance => WIRE_DROPOFF_DISTANCE,
        Param::WireSplineDropoffDistances => WIRE_SPLINE_DROPOFF_DISTANCES,
        Param::WireScale => WIRE_SCALE,
        Param::WireSplineScales => WIRE_SPLINE_SCALES,
        Param::WireRotation => WIRE_ROTATION,
        Param::WireTension => WIRE_TENSION,
        Param::WireCrossingEffect => WIRE_CROSSING_EFFECT,
        Param::WireLocalInfluence => WIRE_LOCAL_INFLUENCE,
    }
}

/// The parameter a `Curvenet` property holds, `None` for a property that is not one (e.g. the
/// surface relationship, or an inherited `Points` attribute besides `points`).
pub fn property_param(name: &str) -> Option<Param> {
    Param::ALL.into_iter().find(|&p| param_property(p) == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trips<T: UsdToken + std::fmt::Debug>() {
        for &(v, t) in T::TOKENS {
            assert_eq!(v.token(), t);
            assert_eq!(T::from_token(t), Some(v));
        }
        assert_eq!(T::from_token("nonsense"), None);
    }

    #[test]
    fn enum_tokens_round_trip() {
        round_trips::<Basis>();
        round_trips::<DeformerMethod>();
        round_trips::<RestPose>();
        round_trips::<Scheme>();
        round_trips::<Boundary>();
        round_trips::<TriangleRule>();
    }

    #[test]
    fn params_and_properties_are_one_to_one() {
        for p in Param::ALL {
            assert_eq!(property_param(param_property(p)), Some(p), "{p:?}");
        }
        assert_eq!(property_param(SURFACE), None);
    }

    /// Token enums list the schema's allowed tokens, no more and no fewer.
    #[test]
    fn curvenet_tokens_are_the_schema_allowed_tokens() {
        fn listed<T: UsdToken>() -> Vec<String> {
            let mut v: Vec<String> = T::TOKENS.iter().map(|(_, t)| t.to_string()).collect();
            v.sort();
            v
        }
        for (prop, tokens) in [
            (BASIS, listed::<Basis>()),
            (DEFORMER, listed::<DeformerMethod>()),
            (REST_POSE, listed::<RestPose>()),
        ] {
            let mut allowed = crate::schema::allowed_tokens(crate::schema::CURVENET, prop);
            allowed.sort();
            assert_eq!(allowed, tokens, "{prop}");
        }
    }
}
