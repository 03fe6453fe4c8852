use super::*;
use serde::Deserialize;

const TEXT: &str = "top = 1\n[mesh]\ncells = 5\n\n[laws]\nsets = [ { label = \"a\" },\n  { label = 7 } ]\n[[load.phases]]\nduration = 1\n[[load.phases]]\nduration = 2\nshape = \"x\"\n";

#[test]
fn lines_are_those_of_the_keys_and_headers() {
    let root = parse(TEXT).unwrap();
    let line = |key: &str| root.line_of(key);
    assert_eq!(line("top"), Some(1));
    assert_eq!(line("[mesh]"), Some(2));
    assert_eq!(line("[mesh] cells"), Some(3));
    assert_eq!(line("[laws.sets[1]] label"), Some(7));
    assert_eq!(line("[load.phases[1]]"), Some(10));
    assert_eq!(line("[load.phases[1]] shape"), Some(12));
    // A key that is not written: its table's header.
    assert_eq!(line("[load.phases[0]] shape"), Some(8));
    // A top-level key that is not written has no line.
    assert_eq!(line("models"), None);
    assert_eq!(
        root.at(&Path::parse("[laws.sets[1]] label").unwrap()).unwrap().path().to_string(),
        "[laws.sets[1]] label"
    );
    // A sweep's varied path is one key: quoted where it names a section, as written where a leaf.
    let sweep = parse("[vary]\n\"load.s_star\" = { linspace = [1, 2] }\n").unwrap();
    let varied = sweep.get("vary").unwrap().get("load.s_star").unwrap();
    assert_eq!(varied.path().to_string(), "[vary] load.s_star");
    assert_eq!(varied.get("linspace").unwrap().path().to_string(), "[vary.\"load.s_star\"] linspace");
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Phase {
    duration: f64,
    shape: Option<Shape>,
    count: Option<u32>,
}

#[derive(Deserialize, Debug)]
#[serde(rename_all = "lowercase")]
enum Shape {
    Ramp,
    Constant,
}

fn phase(text: &str) -> Error {
    let root = parse(&format!("[[load.phases]]\nduration = 1\n[[load.phases]]\n{text}")).unwrap();
    root.get("load").unwrap().get("phases").unwrap().read::<Vec<Phase>>().unwrap_err()
}

#[test]
fn errors_say_where_and_what_as_data() {
    let e = phase("duration = \"long\"");
    assert_eq!((e.path.to_string(), e.line), ("[load.phases[1]] duration".to_string(), Some(4)));
    assert_eq!(e.problem, Problem::Type { expected: "a number", found: "the string \"long\"".into() });
    let e = phase("duration = 2\n\ncolour = 1");
    assert_eq!((e.path.to_string(), e.line), ("[load.phases[1]] colour".to_string(), Some(6)));
    assert_eq!(e.problem, Problem::UnknownField { field: "colour".into(), allowed: &["duration", "shape", "count"] });
    let e = phase("shape = \"ramp\"");
    assert_eq!(
        (e.path.to_string(), e.line, e.problem),
        ("[load.phases[1]] duration".to_string(), Some(3), Problem::MissingField("duration"))
    );
    let e = phase("duration = 2\nshape = \"step\"");
    assert_eq!(
        e.to_string(),
        "line 5: [load.phases[1]] shape: \"step\" is not allowed: must be \"ramp\" or \"constant\""
    );
    let e = phase("duration = 2\ncount = -1");
    assert_eq!(e.to_string(), "line 5: [load.phases[1]] count: expected a positive integer, found the integer -1");
    let e = phase("duration = 2\ncount = 4294967296");
    assert!(e.to_string().ends_with("found the integer 4294967296"), "{e}");
    let e = phase("duration = 1979-05-27T07:32:00Z");
    assert_eq!(
        e.to_string(),
        "line 4: [load.phases[1]] duration: expected a number, found the date-time 1979-05-27T07:32:00Z"
    );
}

#[test]
fn numbers_that_do_not_fit_name_their_key() {
    let e = parse("[mesh]\n# a comment\ncells = 18446744073709551616\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 3: [mesh] cells: 18446744073709551616 is not allowed: must be an integer in [-2^63, 2^63)"
    );
    let e = parse("[material]\nnu = 0.3\nE_m = 1e400").unwrap_err();
    assert_eq!(e.to_string(), "line 3: [material] E_m: 1e400 is not allowed: must be a finite number");
    let e = parse("x = [1, 2e999]").unwrap_err();
    assert_eq!(e.path.to_string(), "x[1]");
    let e = parse("nu = = 0.3").unwrap_err();
    assert!(matches!(e.problem, Problem::Syntax(_)) && e.line == Some(1), "{e:?}");
}

#[test]
fn paths_print_and_parse_in_the_scenario_form() {
    for key in ["models", "[mesh] cells", "[laws.sets[1]] E_m", "[output] times[1]", "[load.phases[0]] points[2]"] {
        assert_eq!(Path::parse(key).unwrap().to_string(), key);
    }
    assert_eq!(Path::parse("[solver] rtol (from --rtol)"), None);
}
