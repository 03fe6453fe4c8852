//! A scenario file as the command line reads it: the [`Scene`] the library runs, and the figures
//! `--plot` draws from its results (`[plot]`), which the scene layer leaves to this one.

use crate::drive::{Cancel, RunOptions};
use crate::plot::PlotOptions;
use crate::scene::{Overrides, Scene, SceneError};
use std::path::Path;

/// A validated scenario: its scene and its figure requests.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The validated scene.
    pub(crate) scene: Scene,
    /// The `[plot]` table: the figures `--plot` draws and their options.
    pub(crate) plot: PlotOptions,
}

impl Scenario {
    /// The validated scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The scene, without the figure requests.
    pub fn into_scene(self) -> Scene {
        self.scene
    }

    /// The `[plot]` table: the figures `--plot` draws and their options.
    pub fn plot(&self) -> &PlotOptions {
        &self.plot
    }

    /// Read and validate a scenario file, with command-line overrides applied before validation.
    pub fn from_file(path: &Path, overrides: &Overrides) -> Result<Self, SceneError> {
        let scene = Scene::from_file(path, overrides)?;
        Self::with_figures(scene, &path.display().to_string())
    }

    /// Parse and validate scenario text; `file` names it in errors, `name` becomes [`Scene::name`].
    pub fn from_toml(text: &str, file: &str, name: &str, overrides: &Overrides) -> Result<Self, SceneError> {
        Self::with_figures(Scene::from_toml(text, file, name, overrides)?, file)
    }

    /// This scenario with keys set by dotted path ([`Scene::replace`]: the same checks and messages),
    /// its figure requests read again from the changed text.
    pub fn replace(&self, values: &[(&str, crate::scene::Value)]) -> Result<Self, SceneError> {
        Self::with_figures(self.scene.replace(values)?, self.scene.file())
    }

    /// The scene's `[plot]` table, read from the text the scene was read from.
    fn with_figures(scene: Scene, file: &str) -> Result<Self, SceneError> {
        // The scene's text has parsed already.
        let root = crate::toml_read::parse(&scene.source).map_err(|e| SceneError {
            file: file.to_string(),
            key: String::new(),
            message: e.to_string(),
        })?;
        // Each error names the key's line, or its section's for a key not written.
        let err = |key: String, message: String| {
            let file = root.line_of(&key).map_or(file.to_string(), |line| format!("{file}:{line}"));
            SceneError { file, key, message }
        };
        let mut plot = PlotOptions::from_node(root.get("plot")).map_err(|(key, m)| err(key, m))?;
        plot.e_f_gpa = Some(scene.material.e_f_gpa);
        // A run's figures are drawn after its solve: what they need is checked before it.
        if !scene.models.is_empty() {
            if let Some((f, what)) = plot.figures.iter().find_map(|f| f.lacking(&scene.output).map(|w| (f, w))) {
                return Err(err(
                    "[plot] figures".into(),
                    format!("\"{f}\" needs {what}, which this scene does not ask for: add it or leave the figure out"),
                ));
            }
        }
        for (figure, options) in plot.per_figure.iter().filter(|(f, _)| f.draws_runs() && !scene.models.is_empty()) {
            let Some(models) = &options.models else { continue };
            if let Some(name) = models.iter().find(|n| !scene.models.iter().any(|m| m.name().eq_ignore_ascii_case(n))) {
                let run: Vec<&str> = scene.models.iter().map(|m| m.name()).collect();
                return Err(err(
                    format!("[plot.{figure}] models"),
                    format!("\"{name}\" is not a model this scene runs (models = {run:?})"),
                ));
            }
        }
        Ok(Scenario { scene, plot })
    }

    /// How to run the scene so that its figures can be drawn: dense time courses when a
    /// time-course figure is asked for.
    pub fn run_options(&self, cancel: Cancel) -> RunOptions {
        RunOptions { figure_courses: self.plot.figures.iter().any(|f| f.is_time_course()), cancel }
    }
}
