//! The bench's peers: the plain-C CVODE program (built here with `cc` against Debian's SUNDIALS
//! and, on request, an optimised SUNDIALS built with `cmake`) and SciPy's BDF (`python3`), run side
//! by side with the library's solver paths. They live with the command line, not in the library.

use std::path::{Path, PathBuf};
use std::process::Command;
use tendon::analysis::bench::{median, BenchRow, PhaseCounts, References};

/// A peer program: how to run it, or why it is skipped.
pub enum Peer {
    /// Run as `prefix... N RTOL ATOL suffix... [profile_flag] PROFILE.csv`.
    Ready {
        name: String,
        prefix: Vec<String>,
        suffix: Vec<String>,
        profile_flag: Option<&'static str>,
    },
    Skipped {
        name: String,
        reason: String,
    },
}

const DEBIAN_PEER: &str = "C CVODE band (Debian SUNDIALS)";

const SCIPY_PEER: &str = "SciPy BDF (exact sparse Jacobian)";

/// The `sundials-sys` release in Cargo.lock, whose vendored SUNDIALS source the optimised peer builds.
pub const SUNDIALS_SYS: &str = "sundials-sys-0.6.2";

/// The SUNDIALS libraries the C peer links.
const PEER_LIBS: [&str; 4] =
    ["-lsundials_cvode", "-lsundials_nvecserial", "-lsundials_sunmatrixband", "-lsundials_sunlinsolband"];

/// The optimised peer: build SUNDIALS from `sundials-sys`' vendored source (cmake, Release, -O3) into
/// `cache` on first use when `build` is set, reusing an earlier build otherwise.
pub struct OptimisedPeer<'a> {
    pub cache: &'a Path,
    pub build: bool,
}

/// Build the C peer into `dir` against Debian's SUNDIALS (and against the optimised build, see
/// [`OptimisedPeer`]), and find Python with SciPy.
pub fn prepare_peers(peers_dir: &Path, dir: &Path, optimised: &OptimisedPeer, progress: impl FnMut(&str)) -> Vec<Peer> {
    let source = peers_dir.join("cvode_band.c");
    let mut peers = vec![c_peer(DEBIAN_PEER.into(), &source, &dir.join("cvode_band"), &[], &["-lm"])];
    peers.push(match optimised_sundials(optimised, progress) {
        Ok((prefix, version)) => {
            let (include, lib) = (format!("-I{}", prefix.join("include").display()), prefix.join("lib"));
            let lib = format!("-L{}", lib.display());
            let name = format!("C CVODE band (SUNDIALS {version} -O3)");
            c_peer(name, &source, &dir.join("cvode_band_opt"), &[&include, &lib], &["-lsundials_core", "-lm"])
        }
        Err(reason) => Peer::Skipped { name: "C CVODE band (SUNDIALS -O3)".into(), reason },
    });
    let script = peers_dir.join("scipy_peer.py");
    let probe = Command::new("python3").args(["-c", "import scipy, numpy"]).output();
    peers.push(match probe {
        Ok(out) if out.status.success() => Peer::Ready {
            name: SCIPY_PEER.into(),
            prefix: vec!["python3".into(), script.display().to_string()],
            suffix: vec!["--method".into(), "BDF".into()],
            profile_flag: Some("--phi-out"),
        },
        Ok(_) => {
            Peer::Skipped { name: SCIPY_PEER.into(), reason: "python3 has no scipy/numpy (pip install scipy)".into() }
        }
        Err(e) => Peer::Skipped { name: SCIPY_PEER.into(), reason: format!("no python3: {e}") },
    });
    peers
}

/// Compile the C peer `source` into `binary` with the system C compiler (-O2, as its Makefile).
fn c_peer(name: String, source: &Path, binary: &Path, flags: &[&str], libs: &[&str]) -> Peer {
    let built = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
        .arg("-O2")
        .args(flags)
        .arg("-o")
        .arg(binary)
        .arg(source)
        .args(PEER_LIBS)
        .args(libs)
        .output();
    match built {
        Ok(out) if out.status.success() => {
            Peer::Ready { name, prefix: vec![binary.display().to_string()], suffix: Vec::new(), profile_flag: None }
        }
        Ok(out) => Peer::Skipped {
            name,
            reason: format!(
                "compiling {} failed: {}",
                source.display(),
                String::from_utf8_lossy(&out.stderr).lines().next().unwrap_or("")
            ),
        },
        Err(e) => Peer::Skipped { name, reason: format!("no C compiler: {e}") },
    }
}

/// The install prefix and SUNDIALS version of the optimised build, building it if asked and absent.
fn optimised_sundials(peer: &OptimisedPeer, mut progress: impl FnMut(&str)) -> Result<(PathBuf, String), String> {
    let prefix = peer.cache.join("install");
    let config = prefix.join("include/sundials/sundials_config.h");
    let version = |config: &Path| {
        let text = std::fs::read_to_string(config).ok()?;
        let line = text.lines().find(|l| l.starts_with("#define SUNDIALS_VERSION "))?;
        Some(line.split('"').nth(1)?.to_string())
    };
    if let Some(v) = version(&config).filter(|_| prefix.join("lib/libsundials_cvode.a").exists()) {
        return Ok((prefix, v));
    }
    if !peer.build {
        return Err(format!(
            "not built yet: `tendon bench --optimised-peer` builds it once (cmake, about 20 s) into {}",
            peer.cache.display()
        ));
    }
    let source = vendored_sundials().ok_or_else(|| {
        format!("no {SUNDIALS_SYS}/vendor under $CARGO_HOME/registry/src (run `cargo fetch` in the project)")
    })?;
    let log_path = peer.cache.join("build.log");
    std::fs::create_dir_all(peer.cache).map_err(|e| format!("cannot create {}: {e}", peer.cache.display()))?;
    let build_dir = peer.cache.join("build");
    let configure: Vec<String> = [
        "-DCMAKE_BUILD_TYPE=Release",
        "-DCMAKE_C_FLAGS_RELEASE=-O3 -DNDEBUG",
        "-DCMAKE_INSTALL_LIBDIR=lib",
        "-DBUILD_SHARED_LIBS=OFF",
        "-DBUILD_STATIC_LIBS=ON",
        "-DBUILD_CVODE=ON",
        "-DBUILD_ARKODE=OFF",
        "-DBUILD_CVODES=OFF",
        "-DBUILD_IDA=OFF",
        "-DBUILD_IDAS=OFF",
        "-DBUILD_KINSOL=OFF",
        "-DEXAMPLES_ENABLE_C=OFF",
        "-DEXAMPLES_INSTALL=OFF",
        // Debian's build, the other peer, uses 64-bit indices too.
        "-DSUNDIALS_INDEX_SIZE=64",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("-DCMAKE_INSTALL_PREFIX={}", prefix.display())])
    .collect();
    let mut log = String::new();
    let steps: [(&str, Vec<String>); 3] = [
        (
            "configure",
            [vec!["-S".into(), source.display().to_string(), "-B".into(), build_dir.display().to_string()], configure]
                .concat(),
        ),
        ("compile", vec!["--build".into(), build_dir.display().to_string(), "-j".into(), "2".into()]),
        ("install", vec!["--install".into(), build_dir.display().to_string()]),
    ];
    for (what, args) in steps {
        progress(&format!("optimised SUNDIALS: cmake {what} ({})", source.display()));
        let out = Command::new("cmake").args(&args).output().map_err(|e| {
            format!("cannot run cmake ({e}): install it (apt-get install cmake) to build the optimised SUNDIALS")
        })?;
        log.push_str(&String::from_utf8_lossy(&out.stdout));
        log.push_str(&String::from_utf8_lossy(&out.stderr));
        let _ = std::fs::write(&log_path, &log);
        if !out.status.success() {
            return Err(format!("cmake {what} failed (log: {})", log_path.display()));
        }
    }
    version(&config).map(|v| (prefix, v)).ok_or_else(|| format!("cmake installed no {}", config.display()))
}

/// `sundials-sys`' vendored SUNDIALS source in cargo's registry.
fn vendored_sundials() -> Option<PathBuf> {
    let home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join(".cargo")))?;
    let registry = std::fs::read_dir(home.join("registry/src")).ok()?;
    registry
        .filter_map(|e| e.ok())
        .map(|e| e.path().join(SUNDIALS_SYS).join("vendor"))
        .find(|p| p.join("CMakeLists.txt").exists())
}

/// Run a ready peer at (cells, rtol, atol) `repeat` times; its one-line report and phi profile.
#[allow(clippy::too_many_arguments)]
pub fn bench_peer(
    name: &str,
    (prefix, suffix, profile_flag): (&[String], &[String], Option<&str>),
    cells: usize,
    rtol: f64,
    atol: f64,
    repeat: usize,
    references: &References,
    scratch: &Path,
) -> Result<BenchRow, String> {
    let profile = scratch.join(format!("peer-{}-{cells}-{rtol:e}.csv", tendon::output::fnv1a(name)));
    let mut walls = Vec::new();
    let mut last = String::new();
    for _ in 0..repeat.max(1) {
        let mut cmd = Command::new(&prefix[0]);
        cmd.args(&prefix[1..]).arg(cells.to_string()).arg(format!("{rtol:e}")).arg(format!("{atol:e}"));
        cmd.args(suffix).args(profile_flag).arg(&profile);
        let out = cmd.output().map_err(|e| format!("{name}: cannot run: {e}"))?;
        if !out.status.success() {
            return Err(format!("{name}: failed: {}", String::from_utf8_lossy(&out.stderr).trim()));
        }
        last = String::from_utf8_lossy(&out.stdout).trim().to_string();
        walls.push(field(&last, "wall_s").ok_or_else(|| format!("{name}: no wall_s in {last:?}"))?);
    }
    let (z, phi) = read_profile(&profile).ok_or_else(|| format!("{name}: unreadable profile {}", profile.display()))?;
    let int = |key: &str| field(&last, key).map_or(0, |v| v as u64);
    let (error_phi, error_r_c, time_error_phi, time_error_r_c) =
        references.errors(cells, &z, &[phi], field(&last, "rc1"));
    Ok(BenchRow {
        solver: name.to_string(),
        model: "FIB",
        cells,
        rtol,
        atol,
        wall_seconds: median(walls),
        steps: int("steps"),
        rhs_evals: int("rhs"),
        jac_evals: int("jac"),
        lin_setups: int("setups"),
        error_phi,
        error_r_c,
        nonlin_iters: 0,
        time_error_phi,
        time_error_r_c,
        floor_per_step: None,
        phases: phase_counts(&last).ok_or_else(|| format!("{name}: no phases in {last:?}"))?,
    })
}

/// `phases=t0:t1:steps:rhs:jac:setups,...` from a peer's report line.
fn phase_counts(line: &str) -> Option<Vec<PhaseCounts>> {
    let list = line.split_whitespace().find_map(|kv| kv.strip_prefix("phases="))?;
    list.split(',')
        .map(|phase| {
            let v: Vec<f64> = phase.split(':').map(|x| x.parse().ok()).collect::<Option<_>>()?;
            let &[t_start, t_end, steps, rhs, jac, setups] = v.as_slice() else { return None };
            Some(PhaseCounts {
                t_start,
                t_end,
                steps: steps as u64,
                rhs_evals: rhs as u64,
                jac_evals: jac as u64,
                lin_setups: setups as u64,
            })
        })
        .collect()
}

/// `key=value` from a peer's report line.
fn field(line: &str, key: &str) -> Option<f64> {
    line.split_whitespace().find_map(|kv| kv.strip_prefix(key)?.strip_prefix('=')?.parse().ok())
}

/// A peer's final profile, from the `Z,phi` file that `bench/peers` write.
fn read_profile(path: &Path) -> Option<(Vec<f64>, Vec<f64>)> {
    let table = tendon::table::Table::from_path(path, &[]).ok()?;
    let numbers = |name| table.numbers(name, tendon::table::Empty::IsError).ok().map(<[f64]>::to_vec);
    Some((numbers("Z")?, numbers("phi")?))
}
