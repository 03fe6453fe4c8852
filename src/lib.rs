pub mod discretisation;
pub mod physics;
pub mod sundials;
