//! The USD side of uniform refinement, on plain data: [`read_refine_inputs`] gathers what a
//! mesh's refinement must carry along (point samples, primvars, skinning, holes, subsets), and
//! [`write_refined_layer`] writes the layer of refined opinions over the input. The refinement
//! itself (OpenSubdiv, and what follows it how) is `curvenet_eval::refine`.

mod arrays;
mod inputs;
mod output;

pub use arrays::{FloatArray, Kind};
pub use inputs::{
    read_refine_inputs, PrimvarInput, RefineInputs, SkinningInput, SubsetInput, Timed,
};
pub use output::{write_refined_layer, Opinion, OutValue};
