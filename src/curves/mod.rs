//! Linear curve schemes used by CMD (thesis ch. 3). Each scheme maps control values
//! (here: the 12-vectors of the key poses) linearly to a curve, so CMD can apply it to affine
//! maps (Lemma 8).

pub mod cubic;

pub use cubic::CubicSpline;
