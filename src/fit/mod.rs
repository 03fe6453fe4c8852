//! Fitting a scene's parameters to measured data.

mod dense;
pub mod lm;
