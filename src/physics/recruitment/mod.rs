//! Recruitment by a distribution of critical stretch (Shearer 2015, Hamedzadeh et al. 2018; docs/model.md,
//! *The recruitment family*).
//!
//! A fibril with crimp angle theta becomes taut at the critical stretch lambda_c = sec theta and then
//! carries E_f (J/lambda_c - 1). With F the area fraction of fibrils with critical stretch at most
//! lambda_c, the fibril stress over E_f is
//!
//!   s_f(J) = c_f int_{lambda_c <= J} (J/lambda_c - 1) dF,   ds_f/dJ = c_f int_{lambda_c <= J} dF/lambda_c,
//!
//! and F(J) is the taut area fraction. Integrating by parts (F = 0 at lambda_c = 1),
//! s_f = c_f [J H(b) + (J/b - 1) F(b)] and ds_f/dJ = c_f [H(b) + F(b)/b] with b = min(J, lambda_max)
//! and H(b) = int_1^b F/lambda^2: every term is positive, so no digits cancel as J -> 1 (the forms
//! in dF do: J G - F with G ~ F). H comes from `quadrature`. The paper's law (eq. 2.31) is the
//! case F = (1 - lambda^-2)/sin^2 theta_0 of `paper::Paper`.
//!
//! Crimped fibrils may carry a small load (`crimped_stiffness` kappa, a fraction of E_f): a fibril
//! carries kappa (J - 1) while crimped and keeps the kappa (lambda_c - 1) it had at recruitment once
//! taut. Summed, c_f kappa [(J - 1) I - (J - b) F(b) - K(b)] with K(b) = int_1^b F dlambda and I the
//! intact fraction, slope c_f kappa (I - F(b)) >= 0: the law stays increasing and its slope at J = 1
//! is c_f kappa I instead of 0 (the diffusivity no longer degenerates there).
//!
//! Static damage breaks a fraction of the population once and for all: the first recruited (lowest
//! lambda_c), the last, or uniformly. The intact population is F clipped to a band of [0, 1]
//! (scaled for uniform breaking), the same formulas hold with it, and the law is still a function
//! of J alone.

mod gamma;
mod linear_crimp;
mod lognormal;
mod paper;
mod progressive;
mod quadrature;
mod table;
mod triangular;
mod uniform;
mod weibull;

use super::{Components, Fib, NeoHookeanCoefficients, StressLaw};
pub use progressive::{InMode, Mode, Progressive};
use quadrature::Panels;
use std::sync::Arc;

/// The area fraction F of fibrils by critical stretch, in x = lambda_c - 1 (so that stretches near 1
/// keep their digits).
pub trait CriticalStretch: Send + Sync + std::fmt::Debug {
    /// F(x), non-decreasing from F(0) = 0 to 1.
    fn cdf(&self, x: f64) -> f64;
    /// The density dF/dx at 0 < x (0 beyond x_max); one-sided (from the right) at a kink.
    fn density(&self, x: f64) -> f64;
    /// lambda_max - 1, where F reaches 1 (infinite for the unbounded distributions).
    fn x_max(&self) -> f64;
    /// The largest x with F(x) = 0 (where the support starts).
    fn x_min(&self) -> f64 {
        0.0
    }
    /// Points of (0, x_max) where F is not smooth (quadrature panels end there).
    fn kinks(&self) -> Vec<f64> {
        Vec::new()
    }
    /// The width in ln x over which F changes (the panels' ratio follows it).
    fn log_width(&self) -> f64 {
        1.2
    }
}

/// The Weibull and gamma shapes allowed: F behaves as x^shape at lambda_c = 1, and the panels
/// resolve that (and a shape's steepness) with a few hundred panels at most inside these bounds.
const MIN_SHAPE: f64 = 0.1;
const MAX_SHAPE: f64 = 50.0;
const SHAPE_RANGE: &str = "in [0.1, 50]";

/// One row of the registry: a distribution, the keys it takes, and how it is built.
pub struct DistributionSpec {
    /// The `distribution` value in `[material.recruitment]`.
    pub name: &'static str,
    /// Its parameter keys (besides `distribution`).
    pub keys: &'static [&'static str],
    /// Whether it is also offered as a distribution of failure strain (not the crimp-profile laws,
    /// which are built from theta_0).
    pub of_strain: bool,
    /// The distribution of the given keys, or why they are refused.
    pub build: fn(&Given) -> Result<Arc<dyn CriticalStretch>, Invalid>,
}

/// Every distribution of `[material.recruitment]`, in the order messages list them.
pub const DISTRIBUTIONS: [DistributionSpec; 8] = [
    DistributionSpec { name: "paper", keys: &[], of_strain: false, build: paper::build },
    DistributionSpec { name: "linear-crimp", keys: &[], of_strain: false, build: linear_crimp::build },
    DistributionSpec { name: "uniform", keys: &["lambda_max"], of_strain: true, build: uniform::build },
    DistributionSpec { name: "triangular", keys: &["lambda_max", "mode"], of_strain: true, build: triangular::build },
    DistributionSpec {
        name: "weibull",
        keys: &["shape", "scale", "lambda_max"],
        of_strain: true,
        build: weibull::build,
    },
    DistributionSpec {
        name: "lognormal",
        keys: &["shape", "scale", "lambda_max"],
        of_strain: true,
        build: lognormal::build,
    },
    DistributionSpec { name: "gamma", keys: &["shape", "scale", "lambda_max"], of_strain: true, build: gamma::build },
    DistributionSpec { name: "table", keys: &["file"], of_strain: true, build: table::build },
];

/// The parameters a distribution is built from: `[material.recruitment]`'s numbers, the material's
/// theta_0 (the crimp-profile laws) and a table's rows (critical stretch, F); or the same of a
/// failure strain's distribution (`variable`).
pub struct Given<'a> {
    /// The crimp angle theta_0.
    pub theta_0: f64,
    /// The keys given and their values.
    pub values: &'a [(String, f64)],
    /// A table's rows, for `"table"`.
    pub rows: Option<&'a [(f64, f64)]>,
    /// Which variable the distribution is of.
    pub variable: &'a Variable,
}

/// What a distribution is of, as its parameters are written: a critical stretch lambda_c (x =
/// lambda_c - 1), or a failure strain (x itself).
#[derive(Debug)]
pub struct Variable {
    /// Subtracted from a written value to give x.
    pub offset: f64,
    /// Whether the crimp-profile laws (built from theta_0) are distributions of it.
    pub crimp: bool,
    /// The key of the support's upper end.
    pub max_key: &'static str,
    /// A table's first column, and how messages name a value and several.
    pub column: &'static str,
    /// The variable's name, one value.
    pub one: &'static str,
    /// Its name, in the plural.
    pub many: &'static str,
}

/// lambda_c, the critical stretch of recruitment.
pub const CRITICAL_STRETCH: Variable = Variable {
    offset: 1.0,
    crimp: true,
    max_key: "lambda_max",
    column: "critical_stretch",
    one: "a critical stretch above 1",
    many: "critical stretches",
};

/// The strain past recruitment at which a fibril breaks.
pub const FAILURE_STRAIN: Variable = Variable {
    offset: 0.0,
    crimp: false,
    max_key: "max",
    column: "failure_strain",
    one: "a strain above 0",
    many: "failure strains",
};

/// A parameter that is not allowed: its key and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// The key refused.
    pub key: String,
    /// Why.
    pub message: String,
}

impl Given<'_> {
    fn get(&self, key: &str) -> Option<f64> {
        self.values.iter().find(|(k, _)| k == key).map(|&(_, v)| v)
    }

    /// A key that must be given and satisfy `ok` (`range` says what is allowed).
    fn need(&self, key: &str, ok: impl Fn(f64) -> bool, range: &str) -> Result<f64, Invalid> {
        match self.get(key) {
            None => Err(Invalid { key: key.into(), message: format!("missing: must be {range}") }),
            Some(v) => check(key, v, ok, range),
        }
    }

    /// An optional key.
    fn optional(&self, key: &str, ok: impl Fn(f64) -> bool, range: &str) -> Result<Option<f64>, Invalid> {
        self.get(key).map(|v| check(key, v, ok, range)).transpose()
    }

    /// A key that must be a value of the variable above its least (a critical stretch above 1),
    /// as x.
    fn need_x(&self, key: &str) -> Result<f64, Invalid> {
        let offset = self.variable.offset;
        Ok(self.need(key, |v| v > offset, self.variable.one)? - offset)
    }

    /// The optional upper end (`lambda_max`) of the distributions on [1, inf), as x_max.
    fn truncation(&self) -> Result<f64, Invalid> {
        let offset = self.variable.offset;
        let x_max = self.optional(self.variable.max_key, |v| v > offset, self.variable.one)?;
        Ok(x_max.map_or(f64::INFINITY, |l| l - offset))
    }
}

fn check(key: &str, v: f64, ok: impl Fn(f64) -> bool, range: &str) -> Result<f64, Invalid> {
    if v.is_finite() && ok(v) {
        Ok(v)
    } else {
        Err(Invalid { key: key.into(), message: format!("{v} is not allowed: must be {range}") })
    }
}

/// F of an unbounded distribution, renormalised on [0, x_max] when truncated.
#[derive(Debug, Clone, Copy)]
struct Truncation {
    x_max: f64,
    norm: f64,
}

impl Truncation {
    fn new(cdf: impl Fn(f64) -> f64, x_max: f64) -> Self {
        Self { x_max, norm: if x_max.is_finite() { cdf(x_max) } else { 1.0 } }
    }

    /// F at x: `cdf`'s, renormalised, and 1 from x_max on.
    fn cdf(&self, x: f64, cdf: impl Fn(f64) -> f64) -> f64 {
        if x >= self.x_max {
            1.0
        } else {
            (cdf(x) / self.norm).min(1.0)
        }
    }

    /// The density at x: `density`'s, renormalised, and 0 from x_max on.
    fn density(&self, x: f64, density: impl Fn(f64) -> f64) -> f64 {
        if x >= self.x_max {
            0.0
        } else {
            density(x) / self.norm
        }
    }
}

/// Which fibrils a static damage breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Which {
    /// The lowest critical stretches first.
    FirstRecruited,
    /// The highest critical stretches first.
    LastRecruited,
    /// Evenly over the critical stretches.
    Uniform,
}

impl Which {
    /// The scenario names of the choices.
    pub const NAMES: [(&'static str, Which); 3] = [
        ("first-recruited", Which::FirstRecruited),
        ("last-recruited", Which::LastRecruited),
        ("uniform", Which::Uniform),
    ];
}

/// `[material.breaking] broken = { fraction, which }`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Broken {
    /// The fraction broken, in [0, 1).
    pub fraction: f64,
    /// Which fibrils.
    pub which: Which,
}

/// `[material.recruitment]` as validated: the distribution's row and its parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Recruitment {
    /// The distribution's name.
    pub distribution: &'static str,
    /// Its keys and values.
    pub values: Vec<(String, f64)>,
    /// A table's (critical stretch, F) rows (recorded: a scene is its content, not its file name).
    #[serde(serialize_with = "rows_as_list")]
    pub rows: Option<Arc<[(f64, f64)]>>,
}

fn rows_as_list<S: serde::Serializer>(rows: &Option<Arc<[(f64, f64)]>>, s: S) -> Result<S::Ok, S::Error> {
    serde::Serialize::serialize(&rows.as_deref(), s)
}

impl Recruitment {
    /// The distribution with the material's theta_0.
    pub fn distribution(&self, theta_0: f64) -> Result<Arc<dyn CriticalStretch>, Invalid> {
        self.build(theta_0, &CRITICAL_STRETCH)
    }

    /// The distribution of failure strain these parameters (written as strains) give.
    pub fn failure_strain(&self) -> Result<Arc<dyn CriticalStretch>, Invalid> {
        self.build(f64::NAN, &FAILURE_STRAIN)
    }

    fn build(&self, theta_0: f64, variable: &Variable) -> Result<Arc<dyn CriticalStretch>, Invalid> {
        let spec = DISTRIBUTIONS
            .iter()
            .find(|d| d.name == self.distribution && (d.of_strain || variable.crimp))
            .ok_or_else(|| Invalid {
                key: "distribution".into(),
                message: format!("\"{}\" is not a registered distribution", self.distribution),
            })?;
        (spec.build)(&Given { theta_0, values: &self.values, rows: self.rows.as_deref(), variable })
    }
}

/// `[material.breaking] failure_strain`: one value, or a distribution of it (independent of the
/// critical stretch).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum FailureStrain {
    /// One failure strain for every fibril.
    Value(f64),
    /// A distribution of failure strains.
    Distribution(Recruitment),
}

/// What the fibrils of the FIB model are beyond the paper: the recruitment law, a crimped-fibril
/// stiffness, static damage. The default is the paper's law.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Fibrils {
    /// The critical-stretch distribution (`None`: the paper's).
    pub recruitment: Option<Recruitment>,
    /// kappa, over E_f.
    pub crimped_stiffness: f64,
    /// Fibrils broken from the start.
    pub broken: Option<Broken>,
    /// eps_f of progressive breaking (`progressive`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure_strain: Option<FailureStrain>,
}

impl Fibrils {
    /// The paper's fibrils: no recruitment section, no crimped stiffness, no damage.
    pub fn is_paper(&self) -> bool {
        *self == Fibrils::default()
    }

    /// The FIB law for these fibrils: the paper's closed form (eq. 2.31) when the distribution is
    /// the paper's and nothing is broken, else the general law.
    pub fn law(&self, c_f: f64, theta_0: f64, e_m: f64, nu: f64) -> Result<Arc<dyn StressLaw>, Invalid> {
        if let Some(p) = self.progressive(c_f, theta_0, e_m, nu)? {
            return Ok(Arc::new(p.in_mode(Mode::Envelope)));
        }
        let paper = self.recruitment.as_ref().is_none_or(|r| r.distribution == "paper");
        if paper && self.broken.is_none() {
            return Ok(Arc::new(Fib::new(c_f, theta_0, e_m, nu).with_crimped_stiffness(self.crimped_stiffness)));
        }
        let population = Population::new(self.distribution(theta_0)?, self.broken);
        Ok(Arc::new(Recruited::new(c_f, NeoHookeanCoefficients::new(e_m, nu), population, self.crimped_stiffness)))
    }

    /// The law with progressive breaking, if these fibrils break (`failure_strain`).
    pub fn progressive(&self, c_f: f64, theta_0: f64, e_m: f64, nu: f64) -> Result<Option<Arc<Progressive>>, Invalid> {
        let Some(failure_strain) = &self.failure_strain else { return Ok(None) };
        let distribution = self.distribution(theta_0)?;
        let population = Population::new(distribution, None);
        let matrix = NeoHookeanCoefficients::new(e_m, nu);
        let kappa = self.crimped_stiffness;
        Ok(Some(Arc::new(match failure_strain {
            FailureStrain::Value(eps_f) => Progressive::new(c_f, matrix, population, kappa, *eps_f),
            FailureStrain::Distribution(d) => {
                Progressive::distributed(c_f, matrix, population, kappa, d.failure_strain()?)
            }
        })))
    }

    fn distribution(&self, theta_0: f64) -> Result<Arc<dyn CriticalStretch>, Invalid> {
        match &self.recruitment {
            Some(r) => r.distribution(theta_0),
            None => Ok(Arc::new(paper::Paper::new(theta_0))),
        }
    }
}

/// The intact fibrils: weight (clamp(F, lo, hi) - lo).
#[derive(Debug, Clone)]
pub struct Population {
    distribution: Arc<dyn CriticalStretch>,
    lo: f64,
    hi: f64,
    weight: f64,
    /// The stretches where the intact band starts and ends (kinks of the intact F).
    kinks: Vec<f64>,
}

impl Population {
    /// The fibrils of a distribution, less a broken fraction.
    pub fn new(distribution: Arc<dyn CriticalStretch>, broken: Option<Broken>) -> Self {
        let (lo, hi, weight) = match broken {
            None => (0.0, 1.0, 1.0),
            Some(Broken { fraction, which: Which::FirstRecruited }) => (fraction, 1.0, 1.0),
            Some(Broken { fraction, which: Which::LastRecruited }) => (0.0, 1.0 - fraction, 1.0),
            Some(Broken { fraction, which: Which::Uniform }) => (0.0, 1.0, 1.0 - fraction),
        };
        let mut kinks = distribution.kinks();
        kinks.extend([lo, hi].into_iter().filter(|&u| u > 0.0 && u < 1.0).map(|u| quantile(distribution.as_ref(), u)));
        Self { distribution, lo, hi, weight, kinks }
    }

    /// The intact taut area fraction at x = J - 1 (0 for x <= 0).
    fn cdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        self.weight * (self.distribution.cdf(x).clamp(self.lo, self.hi) - self.lo)
    }

    /// I, the intact fraction.
    fn intact(&self) -> f64 {
        self.weight * (self.hi - self.lo)
    }
}

/// The x with F(x) = u, by bisection to the last bit.
fn quantile(d: &dyn CriticalStretch, u: f64) -> f64 {
    let mut hi = if d.x_max().is_finite() { d.x_max() } else { 1.0 };
    while d.x_max().is_infinite() && d.cdf(hi) < u {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..2000 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if d.cdf(mid) < u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// x beyond which an unbounded F is 1 in floating point (the truncation loses nothing).
fn saturation(d: &dyn CriticalStretch) -> f64 {
    if d.x_max().is_finite() {
        return d.x_max();
    }
    let mut x = 1e-3;
    while d.cdf(x) < 1.0 && x < 1e300 {
        x *= 2.0;
    }
    x
}

/// The FIB law with a general recruitment (module documentation).
#[derive(Debug, Clone)]
pub struct Recruited {
    c_f: f64,
    matrix: NeoHookeanCoefficients,
    kappa: f64,
    population: Population,
    panels: Panels,
    bounded: bool,
}

impl Recruited {
    /// The law of c_f, the matrix, the fibril population and the crimped stiffness kappa.
    pub fn new(c_f: f64, matrix: NeoHookeanCoefficients, population: Population, kappa: f64) -> Self {
        let x_top = saturation(population.distribution.as_ref());
        let ratio = (-population.distribution.log_width().min(1.2)).exp();
        let panels = Panels::new(&|x| population.cdf(x), x_top, &population.kinks, ratio);
        let bounded = population.distribution.x_max().is_finite();
        Self { c_f, matrix, kappa, population, panels, bounded }
    }

    /// (s_f, ds_f/dphi, taut area fraction) at J = 1 + phi.
    fn fibrils(&self, phi: f64) -> (f64, f64, f64) {
        let intact = self.population.intact();
        if phi <= 0.0 {
            // Every fibril crimped.
            return (self.c_f * self.kappa * intact * phi, self.c_f * self.kappa * intact, 0.0);
        }
        let cdf = |x: f64| self.population.cdf(x);
        let y = phi.min(self.panels.x_top());
        let (h, k) = self.panels.integrals(&cdf, y);
        let f = cdf(y);
        let (s, ds) = self.sums(phi, y, Sums { h, k, f, intact });
        (s, ds, f)
    }

    /// (s_f, ds_f/dphi) at phi > 0 from the intact population's integrals up to y = min(phi, x_top)
    /// (module documentation).
    fn sums(&self, phi: f64, y: f64, Sums { h, k, f, intact }: Sums) -> (f64, f64) {
        let (j, b) = (1.0 + phi, 1.0 + y);
        let beyond = phi - y;
        let mut s = j * h + beyond / b * f;
        let mut ds = h + f / b;
        if self.kappa != 0.0 {
            s += self.kappa * (phi * intact - beyond * f - k);
            ds += self.kappa * (intact - f);
        }
        (self.c_f * s, self.c_f * ds)
    }
}

/// The intact population's H(y), K(y), F(y) and intact fraction I.
#[derive(Debug, Clone, Copy)]
struct Sums {
    h: f64,
    k: f64,
    f: f64,
    intact: f64,
}

impl StressLaw for Recruited {
    fn name(&self) -> &'static str {
        "FIB"
    }
    fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
        let (sf, dsf, _) = self.fibrils(phi);
        let (sm, dsm) = self.matrix.stress_and_slope_with(phi, 1.0 / (1.0 + phi));
        let w = 1.0 - self.c_f;
        (sf + w * sm, dsf + w * dsm)
    }
    fn components(&self, phi: f64) -> Option<Components> {
        let (s_f, _, taut) = self.fibrils(phi);
        Some(Components {
            s_f,
            s_m: (1.0 - self.c_f) * self.matrix.stress(phi),
            e_f: s_f,
            e_m: (1.0 - self.c_f) * phi,
            // The radius of the taut core were fibrils ordered outward by critical stretch, as in
            // the paper's crimp profiles (there R_c^2 is the taut area fraction).
            r_c: taut.sqrt(),
            taut_area: taut,
            broken: 1.0 - self.population.intact(),
        })
    }
    fn phi_c(&self) -> Option<f64> {
        self.bounded.then(|| self.panels.x_top())
    }
}

#[cfg(test)]
mod tests;
