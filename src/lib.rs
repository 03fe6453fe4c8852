//! `tendon`: the non-linear poroelastic tendon model with crimped fibre recruitment (FIB) and its
//! neo-Hookean comparison (NH), solved with SUNDIALS IDA or CVODE.
//!
//! The crate is a library first; the `tendon` command line is a thin layer over it. Parse a
//! [`Scene`] (the one way to make one: every scene has passed the checks), [`run`] it, and read or
//! write the [`Results`]:
//!
//! ```
//! use tendon::scene::{Overrides, Scene, Value};
//!
//! let scene = Scene::from_toml(
//!     r#"
//!     models = ["FIB"]
//!     [load]
//!     kind = "load-unload"
//!     s_star = 0.069          # GPa
//!     t1 = 3.0
//!     t2 = 21.0
//!     [mesh]
//!     cells = 200
//!     [output]
//!     times = [3.0, 21.0]
//!     probes = [1.0]
//!     probe_fields = ["phi", "R_c"]
//!     "#,
//!     "example.toml",
//!     "example",
//!     &Overrides::default(),
//! )?;
//! let results = tendon::run(&scene);
//! let fib = &results.models[0];
//! let r_c = fib.probes.as_ref().unwrap().column("R_c").unwrap();
//! assert_eq!(r_c[0], 1.0); // all fibrils taut at the end of loading
//! assert!((r_c[1] - 0.26).abs() < 0.01); // about 26% still taut at t = 21 (the paper's figure 6b)
//!
//! // A scene is made by the parser and read through accessors; `replace` is the one way to change it,
//! // validated again as the file would be.
//! assert_eq!((scene.cells(), scene.models()[0].name()), (200, "FIB"));
//! let finer = scene.replace(&[("mesh.cells", Value::Integer(400))])?;
//! assert_eq!(finer.cells(), 400);
//! assert!(scene.replace(&[("material.nu", Value::Float(0.7))]).is_err()); // nu must be in [0, 0.5)
//!
//! // The results as one set: written into a staging folder, swapped into place by one rename.
//! let dir = std::env::temp_dir().join("tendon-doc-example");
//! let options = tendon::drive::RunOptions::default();
//! let content = tendon::output::scene_content(&scene, &options, false);
//! let hash = tendon::output::content_hash(&content);
//! let writes = tendon::output::planned_files(&scene, &options);
//! let mut set = tendon::output::ResultSet::claim(&dir, &content, &hash, &writes, true)?;
//! tendon::output::write_results(set.staging(), &scene, &options, &results)?;
//! set.commit(results.completed())?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod analysis;
pub mod discretisation;
pub mod drive;
pub mod exit;
pub mod fit;
pub mod output;
pub mod physics;
pub mod plot;
pub mod scenario;
pub mod scene;
pub mod stop;
pub mod sundials;
pub mod sweep;
pub mod table;
pub mod toml_read;

pub use drive::{run, Results};
pub use scene::Scene;
