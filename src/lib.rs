pub mod analysis;
pub mod discretisation;
pub mod drive;
pub mod output;
pub mod physics;
pub mod scene;
pub mod sundials;
