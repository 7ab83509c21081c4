//! USD's floating-point arrays as flat `f32` data for OpenSubdiv's primvar refiner, and back.
//!
//! OpenSubdiv interpolates `f32`; double-precision primvars go through it in `f32` and are
//! written back as doubles (their refined values carry `f32` precision).

use openusd::gf;
use openusd::sdf::Value;

/// An array's element type: its scalar and how many scalars each element has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Float(usize),
    Double(usize),
}

impl Kind {
    pub fn components(self) -> usize {
        match self {
            Kind::Float(n) | Kind::Double(n) => n,
        }
    }
}

/// A float or double array as flat `f32` scalars, with its element type.
#[derive(Clone, Debug, PartialEq)]
pub struct FloatArray {
    pub kind: Kind,
    pub data: Vec<f32>,
}

impl FloatArray {
    /// The array `v` holds, or `None` for a type that cannot be interpolated (ints, tokens, …).
    pub(crate) fn from_value(v: &Value) -> Option<FloatArray> {
        to_floats(v).map(|(kind, data)| FloatArray { kind, data })
    }

    pub(crate) fn into_value(self) -> Value {
        from_floats(self.kind, self.data)
    }
}

fn widen(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

/// The array's scalars, or `None` for a type that cannot be interpolated (ints, tokens, …).
fn to_floats(v: &Value) -> Option<(Kind, Vec<f32>)> {
    use bytemuck::cast_slice;
    Some(match v {
        Value::FloatVec(a) => (Kind::Float(1), a.clone()),
        Value::Vec2fVec(a) => (Kind::Float(2), cast_slice::<_, f32>(a).to_vec()),
        Value::Vec3fVec(a) => (Kind::Float(3), cast_slice::<_, f32>(a).to_vec()),
        Value::Vec4fVec(a) => (Kind::Float(4), cast_slice::<_, f32>(a).to_vec()),
        Value::DoubleVec(a) => (Kind::Double(1), widen(a)),
        Value::Vec2dVec(a) => (Kind::Double(2), widen(cast_slice::<_, f64>(a))),
        Value::Vec3dVec(a) => (Kind::Double(3), widen(cast_slice::<_, f64>(a))),
        Value::Vec4dVec(a) => (Kind::Double(4), widen(cast_slice::<_, f64>(a))),
        _ => return None,
    })
}

/// The array of `kind` holding `data` (whose length is a multiple of the components).
fn from_floats(kind: Kind, data: Vec<f32>) -> Value {
    let d = |data: &[f32]| -> Vec<f64> { data.iter().map(|&x| x as f64).collect() };
    match kind {
        Kind::Float(1) => Value::FloatVec(data),
        Kind::Float(2) => Value::Vec2fVec(bytemuck::cast_slice::<f32, gf::Vec2f>(&data).to_vec()),
        Kind::Float(3) => Value::Vec3fVec(bytemuck::cast_slice::<f32, gf::Vec3f>(&data).to_vec()),
        Kind::Float(_) => Value::Vec4fVec(bytemuck::cast_slice::<f32, gf::Vec4f>(&data).to_vec()),
        Kind::Double(1) => Value::DoubleVec(d(&data)),
        Kind::Double(2) => {
            Value::Vec2dVec(bytemuck::cast_slice::<f64, gf::Vec2d>(&d(&data)).to_vec())
        }
        Kind::Double(3) => {
            Value::Vec3dVec(bytemuck::cast_slice::<f64, gf::Vec3d>(&d(&data)).to_vec())
        }
        Kind::Double(_) => {
            Value::Vec4dVec(bytemuck::cast_slice::<f64, gf::Vec4d>(&d(&data)).to_vec())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_round_trip_through_floats() {
        let values = [
            Value::FloatVec(vec![1.0, 2.0]),
            Value::Vec2fVec(vec![gf::vec2f(1.0, 2.0)]),
            Value::Vec3fVec(vec![gf::vec3f(1.0, 2.0, 3.0)]),
            Value::Vec4fVec(vec![gf::vec4f(1.0, 2.0, 3.0, 4.0)]),
            Value::DoubleVec(vec![0.5]),
            Value::Vec2dVec(vec![gf::vec2d(1.0, 2.0)]),
            Value::Vec3dVec(vec![gf::vec3d(1.0, 2.0, 3.0)]),
            Value::Vec4dVec(vec![gf::vec4d(1.0, 2.0, 3.0, 4.0)]),
        ];
        for v in values {
            let (kind, data) = to_floats(&v).unwrap();
            assert_eq!(data.len() % kind.components(), 0);
            assert_eq!(from_floats(kind, data), v);
        }
        assert!(to_floats(&Value::IntVec(vec![1])).is_none());
    }
}
